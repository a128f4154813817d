//! A deterministic static cost of a SPIR-V module: the instructions of the functions that the
//! entry point can reach (its own body and every function it calls, transitively), with the
//! image-sampling instructions counted apart.
//!
//! Dead functions (naga keeps every function of the source) do not count, so a specialized
//! variant that calls only its model's code costs exactly that code. The same file is
//! compiled into `build.rs` (to bake the per-model costs) and into the library (to report
//! the cost of any variant), so there is one implementation.

/// What [`static_cost`] counts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StaticCost {
    /// Instructions inside the reachable functions (`OpFunction` to `OpFunctionEnd`).
    pub instructions: u32,
    /// Of those, image-sampling instructions (`OpImageSample*`, `OpImageFetch`,
    /// `OpImageGather`, `OpImageDrefGather`).
    pub image_samples: u32,
}

/// Weight of one filtered image sample in [`StaticCost::weighted`], in instructions. A
/// bilinear cube sample on a CPU rasteriser (llvmpipe) is face selection and coordinate
/// arithmetic (about 16 operations) plus four fetches and three lerps per channel (about 16
/// more): 32, stated rather than measured, so that the static cost orders a texture lookup
/// with arithmetic of the same size.
pub const SAMPLE_WEIGHT: u32 = 32;

impl StaticCost {
    /// `instructions + (SAMPLE_WEIGHT − 1) × image_samples`: each sample counts as
    /// [`SAMPLE_WEIGHT`] instructions instead of one.
    pub fn weighted(&self) -> u32 {
        self.instructions + (SAMPLE_WEIGHT - 1) * self.image_samples
    }
}

const OP_ENTRY_POINT: u32 = 15;
const OP_FUNCTION: u32 = 54;
const OP_FUNCTION_END: u32 = 56;
const OP_FUNCTION_CALL: u32 = 57;
/// `OpImageSampleImplicitLod` (87) to `OpImageDrefGather` (97), without `OpImageRead` (98).
const IMAGE_SAMPLING: std::ops::RangeInclusive<u32> = 87..=97;

/// The static cost of the first entry point of `words` (a SPIR-V module), or `None` if the
/// words are not a well-formed module with an entry point.
pub fn static_cost(words: &[u32]) -> Option<StaticCost> {
    if words.len() < 5 || words[0] != 0x0723_0203 {
        return None;
    }
    // Per function id: (instructions, image samples, callees).
    let mut functions: Vec<(u32, StaticCost, Vec<u32>)> = Vec::new();
    let mut entry = None;
    let mut current: Option<usize> = None;
    let mut i = 5;
    while i < words.len() {
        let count = (words[i] >> 16) as usize;
        let op = words[i] & 0xffff;
        if count == 0 || i + count > words.len() {
            return None;
        }
        let operand = |k: usize| words.get(i + k).copied();
        match op {
            OP_ENTRY_POINT if entry.is_none() => entry = operand(2),
            OP_FUNCTION => {
                functions.push((operand(2)?, StaticCost::default(), Vec::new()));
                current = Some(functions.len() - 1);
            }
            _ => {}
        }
        if let Some(f) = current {
            let (_, cost, callees) = &mut functions[f];
            cost.instructions += 1;
            if IMAGE_SAMPLING.contains(&op) {
                cost.image_samples += 1;
            }
            if op == OP_FUNCTION_CALL {
                callees.push(operand(3)?);
            }
        }
        if op == OP_FUNCTION_END {
            current = None;
        }
        i += count;
    }
    let mut reached = vec![false; functions.len()];
    let mut stack = vec![entry?];
    let mut total = StaticCost::default();
    while let Some(id) = stack.pop() {
        let k = functions.iter().position(|(f, _, _)| *f == id)?;
        if std::mem::replace(&mut reached[k], true) {
            continue;
        }
        let (_, cost, callees) = &functions[k];
        total.instructions += cost.instructions;
        total.image_samples += cost.image_samples;
        stack.extend(callees);
    }
    Some(total)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hand-assembled module: entry `%1` calls `%2`; `%3` is dead and samples an image.
    fn module() -> Vec<u32> {
        let ins = |op: u32, operands: &[u32]| {
            let mut v = vec![((operands.len() as u32 + 1) << 16) | op];
            v.extend_from_slice(operands);
            v
        };
        let mut w = vec![0x0723_0203, 0x0001_0300, 0, 10, 0];
        w.extend(ins(OP_ENTRY_POINT, &[4, 1, 0x6e69_616d, 0]));
        for (id, body) in [(1u32, vec![57u32]), (2, vec![129, 129]), (3, vec![88, 88])] {
            w.extend(ins(OP_FUNCTION, &[9, id, 0, 8]));
            w.extend(ins(248, &[20 + id])); // OpLabel
            for op in body {
                match op {
                    OP_FUNCTION_CALL => w.extend(ins(op, &[9, 30, 2])),
                    _ => w.extend(ins(op, &[9, 31, 32, 33])),
                }
            }
            w.extend(ins(253, &[])); // OpReturn
            w.extend(ins(OP_FUNCTION_END, &[]));
        }
        w
    }

    #[test]
    fn counts_only_functions_the_entry_point_reaches() {
        // %1: OpFunction, OpLabel, OpFunctionCall, OpReturn, OpFunctionEnd = 5;
        // %2: OpFunction, OpLabel, 2 × OpIAdd, OpReturn, OpFunctionEnd = 6; %3 is dead.
        let cost = static_cost(&module()).unwrap();
        assert_eq!(
            cost,
            StaticCost {
                instructions: 11,
                image_samples: 0
            }
        );
    }

    #[test]
    fn samples_are_weighted_and_malformed_modules_refused() {
        let mut w = module();
        // Make the entry point call %3 (the sampling function) instead of %2.
        let call = w
            .iter()
            .position(|&x| x == ((4 << 16) | OP_FUNCTION_CALL))
            .unwrap();
        w[call + 3] = 3;
        let cost = static_cost(&w).unwrap();
        assert_eq!(cost.image_samples, 2);
        assert_eq!(cost.weighted(), cost.instructions + 2 * (SAMPLE_WEIGHT - 1));
        assert_eq!(static_cost(&w[..w.len() - 3]), None);
        assert_eq!(static_cost(&[1, 2, 3]), None);
    }
}
