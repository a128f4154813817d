//! The node hierarchy's shape: a forest (glTF 2.0 §3.5.3), checked before any traversal.
//!
//! Invariant: after [`check_hierarchy`], every child index names a node, no node is its own
//! ancestor and none has two parents, so the node walk cannot loop.

use super::accessors::Asset;
use crate::scene::SceneError;

/// The node hierarchy must be a forest (glTF 2.0 §3.5.3: no node is its own ancestor, none
/// has two parents), checked over every node, reachable from a scene or not, so a cycle is
/// an error even where the traversal would never enter it.
pub(super) fn check_hierarchy(asset: &Asset) -> Result<(), SceneError> {
    let nodes = &asset.root.nodes;
    let label = |n: usize| match nodes[n].name.as_deref() {
        Some(name) => format!("nodes[{n}] (\"{name}\")"),
        None => format!("nodes[{n}]"),
    };
    for (p, node) in nodes.iter().enumerate() {
        for (k, c) in node.children.iter().flatten().enumerate() {
            let c = c.value();
            let field = format!("nodes[{p}].children[{k}]");
            if c >= nodes.len() {
                return Err(asset.err(field, format!("nodes[{c}] does not exist")));
            }
            if c == p {
                return Err(asset.err(
                    field,
                    format!(
                        "the node hierarchy has a cycle: {} is its own child",
                        label(p)
                    ),
                ));
            }
        }
    }
    // Cycles: depth-first over the child edges from every node; 0 = unseen, 1 = on the
    // current path, 2 = done.
    let children = |n: usize| -> Vec<usize> {
        nodes[n]
            .children
            .iter()
            .flatten()
            .map(|c| c.value())
            .collect()
    };
    let mut state = vec![0u8; nodes.len()];
    for start in 0..nodes.len() {
        if state[start] != 0 {
            continue;
        }
        state[start] = 1;
        let mut stack = vec![(start, children(start), 0usize)];
        while let Some((n, kids, next)) = stack.last_mut() {
            let Some(&c) = kids.get(*next) else {
                state[*n] = 2;
                stack.pop();
                continue;
            };
            let (parent, k) = (*n, *next);
            *next += 1;
            match state[c] {
                1 => {
                    return Err(asset.err(
                        format!("nodes[{parent}].children[{k}]"),
                        format!(
                            "the node hierarchy has a cycle: {} is its own ancestor",
                            label(c)
                        ),
                    ))
                }
                0 => {
                    state[c] = 1;
                    stack.push((c, children(c), 0));
                }
                _ => {}
            }
        }
    }
    // No node has two parents.
    let mut parent: Vec<Option<usize>> = vec![None; nodes.len()];
    for (p, node) in nodes.iter().enumerate() {
        for (k, c) in node.children.iter().flatten().enumerate() {
            let c = c.value();
            if let Some(q) = parent[c] {
                return Err(asset.err(
                    format!("nodes[{p}].children[{k}]"),
                    format!(
                        "{} is a child of both nodes[{q}] and nodes[{p}] (the node hierarchy \
                         must be a tree)",
                        label(c)
                    ),
                ));
            }
            parent[c] = Some(p);
        }
    }
    Ok(())
}
