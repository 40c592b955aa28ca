//! "Did you mean" for unknown keys: a key of the same last name in another section, else the
//! closest key or section by edit distance, else a key the unknown one is a prefix of.

use crate::keys::{keys, sections};

/// The known key or section closest to `unknown`, when one is close enough to be a likely typo.
pub(crate) fn suggest(unknown: &str) -> Option<&'static str> {
    let unknown = unknown.to_ascii_lowercase();
    let mut candidates: Vec<&'static str> = keys().iter().map(|k| k.name).collect();
    candidates.extend(sections());

    let keys_only: Vec<&'static str> = keys().iter().map(|k| k.name).collect();
    let last = last_segment(&unknown);
    // A known name in the wrong section (`hunters = 4` at the top) beats a near spelling.
    if let Some(exact) = keys_only.iter().find(|k| last_segment(k) == last) {
        return Some(exact);
    }
    let tolerance = (unknown.chars().count() / 4).max(1);
    if let Some((d, best)) = closest(&unknown, &candidates, |c| c)
        && d <= tolerance
    {
        return Some(best);
    }
    if let Some((d, best)) = closest(last, &keys_only, last_segment)
        && d <= (last.chars().count() / 4).max(1)
    {
        return Some(best);
    }
    if unknown.chars().count() >= 3 {
        return keys_only
            .into_iter()
            .find(|k| k.starts_with(unknown.as_str()));
    }
    None
}

fn last_segment(name: &str) -> &str {
    name.rsplit('.').next().unwrap_or(name)
}

/// The candidate whose projection is nearest to `target` (first in order on ties).
fn closest(
    target: &str,
    candidates: &[&'static str],
    project: impl Fn(&'static str) -> &'static str,
) -> Option<(usize, &'static str)> {
    let mut best: Option<(usize, &'static str)> = None;
    for &c in candidates {
        let d = distance(target, project(c));
        if best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, c));
        }
    }
    best
}

/// Optimal string alignment distance: insertions, deletions, substitutions and transpositions of
/// neighbours each cost 1, so `widht` is one edit from `width`.
pub(crate) fn distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let cols = b.len() + 1;
    let mut d = vec![0usize; (a.len() + 1) * cols];
    for i in 0..=a.len() {
        d[i * cols] = i;
    }
    for (j, cell) in d.iter_mut().enumerate().take(cols) {
        *cell = j;
    }
    for i in 1..=a.len() {
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut v = (d[(i - 1) * cols + j] + 1)
                .min(d[i * cols + j - 1] + 1)
                .min(d[(i - 1) * cols + j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                v = v.min(d[(i - 2) * cols + j - 2] + 1);
            }
            d[i * cols + j] = v;
        }
    }
    d[a.len() * cols + b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances() {
        assert_eq!(distance("", ""), 0);
        assert_eq!(distance("abc", ""), 3);
        assert_eq!(distance("", "ab"), 2);
        assert_eq!(distance("width", "widht"), 1);
        assert_eq!(distance("kitten", "sitting"), 3);
        assert_eq!(distance("grid", "gird"), 1);
    }

    #[test]
    fn suggestions() {
        assert_eq!(suggest("grid.widht"), Some("grid.width"));
        assert_eq!(suggest("gird"), Some("grid"));
        assert_eq!(suggest("gatherer.qeueu"), Some("gatherer.queue"));
        assert_eq!(suggest("Grid.Width"), Some("grid.width"));
        assert_eq!(suggest("hunters"), Some("agents.hunters"));
        assert_eq!(suggest("grid.hunters"), Some("agents.hunters"));
        assert_eq!(suggest("grid.hunter"), Some("agents.speed.hunter"));
        assert_eq!(suggest("seed"), Some("mission.seed"));
        assert_eq!(suggest("cost.rho_h"), Some("cost.rho_hunter"));
        assert_eq!(suggest("speed.hunter"), Some("agents.speed.hunter"));
        assert_eq!(suggest("completely.unrelated"), None);
        assert_eq!(suggest("x"), None);
    }
}
