//! Specialization constants for naga's SPIR-V: naga's writer never emits `OpSpecConstant`, so
//! a shader writes a *placeholder* float where it wants one, and [`specialize_placeholders`]
//! turns each into `OpSpecConstant` with its `SpecId` (and every constant composite built
//! from one into `OpSpecConstantComposite`). A pipeline then sets the values through
//! `VkSpecializationInfo`, and the driver compiles them in as constants.
//!
//! The placeholder of `SpecId` k is the f32 [`PLACEHOLDER_BASE`]` + k` for k below
//! [`MAX_SPEC_IDS`]: integers under 2²⁴, so the GLSL literal is exact whatever the parser's
//! rounding, and far from any value a shader holds. The same file is compiled into `build.rs`
//! (which converts every module) and into the library (which tests the conversion).

/// The placeholder of `SpecId` 0 (`16777000.0`): `SpecId` k is written `16777000.0 + k`.
pub const PLACEHOLDER_BASE: u32 = 16_777_000;
/// Placeholders recognised: `SpecId`s `0..MAX_SPEC_IDS`.
pub const MAX_SPEC_IDS: u32 = 128;
// Every placeholder is an integer below 2^24: exact in f32.
const _: () = assert!(PLACEHOLDER_BASE + MAX_SPEC_IDS < 1 << 24);

const MAGIC: u32 = 0x0723_0203;
const OP_TYPE_FLOAT: u32 = 22;
const OP_CONSTANT: u32 = 43;
const OP_CONSTANT_COMPOSITE: u32 = 44;
const OP_SPEC_CONSTANT: u32 = 50;
const OP_SPEC_CONSTANT_COMPOSITE: u32 = 51;
const OP_DECORATE: u32 = 71;
const DECORATION_SPEC_ID: u32 = 1;
/// `OpTypeVoid` to `OpTypeForwardPointer`: the first of these ends the annotations.
const TYPE_DECLARATIONS: std::ops::RangeInclusive<u32> = 19..=39;

/// The `SpecId` that f32 `bits` is the placeholder of, if any.
pub fn placeholder_id(bits: u32) -> Option<u32> {
    let v = f32::from_bits(bits);
    let base = PLACEHOLDER_BASE as f32;
    (v >= base && v < base + MAX_SPEC_IDS as f32 && v.fract() == 0.0).then_some((v - base) as u32)
}

/// `words` (a SPIR-V module) with every placeholder `OpConstant` made an `OpSpecConstant`
/// decorated with its `SpecId`, and the constant composites that hold one (transitively)
/// made `OpSpecConstantComposite`. Returns the new words and the `SpecId`s, ascending; a
/// module without placeholders comes back unchanged. Errors: words that are not a module,
/// or two constants with one placeholder.
pub fn specialize_placeholders(words: &[u32]) -> Result<(Vec<u32>, Vec<u32>), String> {
    if words.len() < 5 || words[0] != MAGIC {
        return Err("not a SPIR-V module".into());
    }
    let mut out = words.to_vec();
    let mut floats = Vec::new();
    // Result ids that are specialization constants (placeholders or composites of them).
    let mut special = std::collections::HashSet::new();
    let mut decorations = Vec::new();
    let mut first_type = None;
    let mut i = 5;
    while i < out.len() {
        let count = (out[i] >> 16) as usize;
        let op = out[i] & 0xffff;
        if count == 0 || i + count > out.len() {
            return Err(format!("malformed instruction at word {i}"));
        }
        if first_type.is_none() && TYPE_DECLARATIONS.contains(&op) {
            first_type = Some(i);
        }
        match op {
            OP_TYPE_FLOAT if count >= 3 && out[i + 2] == 32 => floats.push(out[i + 1]),
            OP_CONSTANT if count == 4 && floats.contains(&out[i + 1]) => {
                if let Some(spec_id) = placeholder_id(out[i + 3]) {
                    if decorations.iter().any(|&(_, s)| s == spec_id) {
                        return Err(format!("SpecId {spec_id}'s placeholder is defined twice"));
                    }
                    out[i] = (out[i] & !0xffff) | OP_SPEC_CONSTANT;
                    special.insert(out[i + 2]);
                    decorations.push((out[i + 2], spec_id));
                }
            }
            // Constituents are defined before the composite, so one pass sees them all.
            OP_CONSTANT_COMPOSITE if out[i + 3..i + count].iter().any(|c| special.contains(c)) => {
                out[i] = (out[i] & !0xffff) | OP_SPEC_CONSTANT_COMPOSITE;
                special.insert(out[i + 2]);
            }
            _ => {}
        }
        i += count;
    }
    if decorations.is_empty() {
        return Ok((out, Vec::new()));
    }
    let at = first_type.ok_or("a module with constants but no types")?;
    decorations.sort_by_key(|&(_, spec_id)| spec_id);
    let inserted: Vec<u32> = decorations
        .iter()
        .flat_map(|&(id, spec_id)| [(4 << 16) | OP_DECORATE, id, DECORATION_SPEC_ID, spec_id])
        .collect();
    out.splice(at..at, inserted);
    Ok((out, decorations.iter().map(|&(_, s)| s).collect()))
}

/// The `SpecId`s that `words` declares (`OpDecorate … SpecId`), ascending.
pub fn spec_ids(words: &[u32]) -> Vec<u32> {
    let mut ids = Vec::new();
    let mut i = 5;
    while i < words.len() {
        let count = (words[i] >> 16) as usize;
        if count == 0 {
            break;
        }
        if words[i] & 0xffff == OP_DECORATE
            && count == 4
            && words.get(i + 2) == Some(&DECORATION_SPEC_ID)
        {
            ids.push(words[i + 3]);
        }
        i += count;
    }
    ids.sort_unstable();
    ids
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inst(op: u32, operands: &[u32]) -> Vec<u32> {
        let mut v = vec![((operands.len() as u32 + 1) << 16) | op];
        v.extend_from_slice(operands);
        v
    }

    /// A hand-assembled module: `%1 = OpTypeFloat 32`, `%2 = OpTypeVector %1 2`, constants
    /// `%3 = 0.5`, `%4 = placeholder 7`, `%5 = placeholder 0`, `%6 = (%3, %3)`,
    /// `%7 = (%3, %4)`, and an annotation before the types.
    fn module() -> Vec<u32> {
        let mut w = vec![MAGIC, 0x0001_0300, 0, 8, 0];
        w.extend(inst(71, &[9, 30, 0])); // OpDecorate %9 Location 0
        w.extend(inst(22, &[1, 32]));
        w.extend(inst(23, &[2, 1, 2]));
        w.extend(inst(43, &[1, 3, 0.5f32.to_bits()]));
        w.extend(inst(43, &[1, 4, (PLACEHOLDER_BASE as f32 + 7.0).to_bits()]));
        w.extend(inst(43, &[1, 5, (PLACEHOLDER_BASE as f32).to_bits()]));
        w.extend(inst(44, &[2, 6, 3, 3]));
        w.extend(inst(44, &[2, 7, 3, 4]));
        w
    }

    #[test]
    fn placeholders_become_spec_constants_and_their_composites_follow() {
        let (out, ids) = specialize_placeholders(&module()).unwrap();
        assert_eq!(ids, vec![0, 7]);
        assert_eq!(spec_ids(&out), vec![0, 7]);
        let ops: Vec<(u32, u32)> = {
            let mut v = Vec::new();
            let mut i = 5;
            while i < out.len() {
                let count = (out[i] >> 16) as usize;
                v.push((out[i] & 0xffff, out[i + 1]));
                i += count;
            }
            v
        };
        // The decorations land after the existing one and before the first type, by SpecId.
        assert_eq!(
            ops,
            vec![
                (71, 9),
                (71, 5),
                (71, 4),
                (22, 1),
                (23, 2),
                (43, 1),
                (50, 1),
                (50, 1),
                (44, 2),
                (51, 2),
            ]
        );
        assert_eq!(out.len(), module().len() + 8);
    }

    #[test]
    fn a_module_without_placeholders_is_unchanged_and_garbage_is_refused() {
        let mut w = module();
        w.truncate(w.len() - 18); // drop both placeholders and the composites
        let (out, ids) = specialize_placeholders(&w).unwrap();
        assert_eq!((out, ids), (w, Vec::new()));
        assert!(specialize_placeholders(&[1, 2, 3]).is_err());
        let mut twice = module();
        twice.extend(inst(43, &[1, 8, (PLACEHOLDER_BASE as f32 + 7.0).to_bits()]));
        assert!(specialize_placeholders(&twice)
            .unwrap_err()
            .contains("SpecId 7"));
    }

    #[test]
    fn placeholder_ids_are_exact_integers_in_range() {
        let base = PLACEHOLDER_BASE as f32;
        assert_eq!(placeholder_id(base.to_bits()), Some(0));
        assert_eq!(placeholder_id((base + 127.0).to_bits()), Some(127));
        assert_eq!(placeholder_id((base + 128.0).to_bits()), None);
        assert_eq!(placeholder_id((base - 1.0).to_bits()), None);
        assert_eq!(placeholder_id(1.0f32.to_bits()), None);
    }
}
