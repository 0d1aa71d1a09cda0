//! Sizes of a scene file checked before MuJoCo's compiler sees it, and the scene's identity.
//!
//! MuJoCo's compiler takes minutes (and no message) on a scene of 100k bodies; coload's
//! largest generated scene (64 arms) has 449 bodies. [`check`] counts the `<body` elements
//! of the file and of every file it `<include>`s (recursively, at most 16 levels deep), with
//! each `<replicate count="n">` counted n times over the bodies it holds, and refuses more
//! than [`MAX_BODIES`].
//!
//! [`compiled_sha256`] identifies the scene as MuJoCo compiled it: the SHA-256 of the binary
//! model (`mj_saveModel`), which holds every number MuJoCo read from every file (included
//! MJCF, meshes, textures), so a change anywhere changes it, and the same content at another
//! path does not.

use std::path::{Path, PathBuf};

use mujoco_rs::prelude::*;
use sha2::{Digest, Sha256};

use super::SceneError;

/// Most bodies a scene may have (documented in `models/README.md`).
pub const MAX_BODIES: usize = 10_000;

/// Deepest chain of `<include>` followed.
const MAX_INCLUDE_DEPTH: usize = 16;

/// Refuse a scene file of more than [`MAX_BODIES`] bodies before MuJoCo compiles it.
///
/// # Errors
/// [`SceneError::Invalid`] naming the count and the limit (or the include chain too deep);
/// unreadable included files are left for MuJoCo to report.
pub fn check(path: &Path) -> Result<(), SceneError> {
    let file = path.display().to_string();
    let n = bodies_in(path, 0).map_err(|reason| SceneError::Invalid { file: file.clone(), element: "mujoco", name: "include".into(), reason })?;
    check_count(&file, n)
}

/// Refuse an MJCF string (a generated scene, `label` in errors) of more than [`MAX_BODIES`]
/// bodies.
///
/// # Errors
/// As [`check`].
pub fn check_xml(xml: &str, label: &str) -> Result<(), SceneError> {
    check_count(label, count_bodies(xml))
}

fn check_count(file: &str, n: usize) -> Result<(), SceneError> {
    if n > MAX_BODIES {
        return Err(SceneError::Invalid {
            file: file.to_owned(),
            element: "worldbody",
            name: "body".into(),
            reason: format!("the scene has {n} bodies, more than the {MAX_BODIES} coload accepts (MuJoCo's compiler takes minutes on such scenes); split the study into smaller scenes"),
        });
    }
    Ok(())
}

/// Bodies in `path` and its includes (saturating).
fn bodies_in(path: &Path, depth: usize) -> Result<usize, String> {
    if depth > MAX_INCLUDE_DEPTH {
        return Err(format!("<include> nested more than {MAX_INCLUDE_DEPTH} deep at {}", path.display()));
    }
    let Ok(text) = std::fs::read_to_string(path) else { return Ok(0) };
    let dir = path.parent().map_or_else(PathBuf::new, Path::to_path_buf);
    let mut total = count_bodies(&text);
    for inc in attribute_values(&text, "<include", "file") {
        total = total.saturating_add(bodies_in(&dir.join(inc), depth + 1)?);
    }
    Ok(total)
}

/// `<body` elements of `text`, with each `<replicate count="n">` ... `</replicate>` block's
/// bodies counted n times (nested blocks multiply).
pub(crate) fn count_bodies(text: &str) -> usize {
    let mut total: usize = 0;
    let mut factors: Vec<usize> = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.find('<') {
        rest = &rest[i..];
        let factor = factors.iter().fold(1usize, |a, &f| a.saturating_mul(f));
        if rest.starts_with("<body") && rest[5..].starts_with(|c: char| c.is_whitespace() || c == '>' || c == '/') {
            total = total.saturating_add(factor);
        } else if rest.starts_with("<replicate") {
            let head = &rest[..rest.find('>').unwrap_or(rest.len())];
            let n = attribute_values(head, "<replicate", "count").first().and_then(|v| v.trim().parse::<usize>().ok()).unwrap_or(1);
            if !head.ends_with('/') {
                factors.push(n.max(1));
            }
        } else if rest.starts_with("</replicate") {
            factors.pop();
        }
        rest = &rest[1..];
    }
    total
}

/// The values of attribute `attr` on every element starting with `tag` in `text`.
fn attribute_values<'a>(text: &'a str, tag: &str, attr: &str) -> Vec<&'a str> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.find(tag) {
        rest = &rest[i + tag.len()..];
        let head = &rest[..rest.find('>').unwrap_or(rest.len())];
        let key = format!("{attr}=");
        if let Some(j) = head.find(&key) {
            let v = &head[j + key.len()..];
            if let Some(q) = v.chars().next().filter(|c| *c == '"' || *c == '\'')
                && let Some(end) = v[1..].find(q)
            {
                out.push(&v[1..1 + end]);
            }
        }
    }
    out
}

/// SHA-256 (hex) of `model` as MuJoCo compiled it (its binary form).
pub fn compiled_sha256(model: &MjModel) -> String {
    let mut buf = vec![0u8; model.size()];
    match model.save_to_buffer(&mut buf) {
        Ok(()) => Sha256::digest(&buf).iter().map(|b| format!("{b:02x}")).collect(),
        Err(e) => format!("unavailable: {e}"),
    }
}

#[cfg(test)]
mod tests {
    use super::count_bodies;

    #[test]
    fn bodies_are_counted_with_replicates() {
        assert_eq!(count_bodies("<worldbody><body name='a'><body/></body><bodyx/></worldbody>"), 2);
        let rep = "<replicate count=\"10\"><body name='b'/><replicate count='3'><body/></replicate></replicate><body/>";
        assert_eq!(count_bodies(rep), 10 + 30 + 1);
    }
}
