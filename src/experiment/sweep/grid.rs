//! The grid of a sweep: `--seeds`, `--shard`, the `--set key=v1,v2` axes, their cartesian
//! product and the cells' canonical keys.

use std::collections::{BTreeMap, BTreeSet};

use toml::Value;

use crate::experiment::overrides;
use crate::experiment::{ExperimentError, Result};

/// Parses `--seeds`: a half-open range `0..8`, an inclusive `0..=7`, a list `1,2,5`, or one seed.
pub fn parse_seeds(s: &str) -> Result<Vec<u64>> {
    let bad = || ExperimentError::BadSeeds {
        arg: s.to_string(),
        reason: "expected a range `0..8` (half-open), `0..=7`, or a list `1,2,5`",
    };
    let s = s.trim();
    let seeds: Vec<u64> = if let Some((a, b)) = s.split_once("..=") {
        let (a, b): (u64, u64) = (
            a.trim().parse().map_err(|_| bad())?,
            b.trim().parse().map_err(|_| bad())?,
        );
        (a..=b).collect()
    } else if let Some((a, b)) = s.split_once("..") {
        let (a, b): (u64, u64) = (
            a.trim().parse().map_err(|_| bad())?,
            b.trim().parse().map_err(|_| bad())?,
        );
        (a..b).collect()
    } else {
        s.split(',')
            .map(|x| x.trim().parse::<u64>().map_err(|_| bad()))
            .collect::<Result<_>>()?
    };
    if seeds.is_empty() {
        return Err(bad());
    }
    let set: BTreeSet<_> = seeds.iter().collect();
    if set.len() != seeds.len() {
        return Err(ExperimentError::BadSeeds {
            arg: s.to_string(),
            reason: "lists a seed twice",
        });
    }
    Ok(seeds)
}

/// Parses `--shard K/N` (1 <= K <= N).
pub fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let bad = || ExperimentError::BadShard { arg: s.to_string() };
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if k == 0 || n == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

/// Splits on commas outside brackets, braces and quotes.
fn split_top_level(s: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut depth = 0i32;
    let mut quote: Option<char> = None;
    let mut cur = String::new();
    for c in s.chars() {
        match quote {
            Some(q) => {
                if c == q {
                    quote = None;
                }
                cur.push(c);
            }
            None => match c {
                '"' | '\'' => {
                    quote = Some(c);
                    cur.push(c);
                }
                '[' | '{' => {
                    depth += 1;
                    cur.push(c);
                }
                ']' | '}' => {
                    depth -= 1;
                    cur.push(c);
                }
                ',' if depth == 0 => out.push(std::mem::take(&mut cur)),
                _ => cur.push(c),
            },
        }
    }
    out.push(cur);
    out
}

/// Parses one axis `key=v1,v2,...` (commas inside `[..]`, `{..}` or quotes do not split).
pub fn parse_axis(arg: &str) -> Result<(String, Vec<Value>)> {
    let (key, values) = arg
        .split_once('=')
        .ok_or_else(|| ExperimentError::BadOverride {
            arg: arg.to_string(),
        })?;
    let key = overrides::normalise_key(key.trim());
    if key.is_empty() {
        return Err(ExperimentError::BadOverride {
            arg: arg.to_string(),
        });
    }
    let vals: Vec<Value> = split_top_level(values)
        .iter()
        .map(|v| v.trim())
        .filter(|v| !v.is_empty())
        .map(overrides::parse_value)
        .collect();
    if vals.is_empty() {
        return Err(ExperimentError::EmptyAxis {
            arg: arg.to_string(),
        });
    }
    Ok((key, vals))
}

/// The grid: the cartesian product of the axes, keys in sorted order (a key given twice: the
/// last one wins). Each cell maps key → value.
pub fn grid(axes: &[(String, Vec<Value>)]) -> Vec<BTreeMap<String, Value>> {
    let mut by_key: BTreeMap<String, Vec<Value>> = BTreeMap::new();
    for (k, v) in axes {
        by_key.insert(k.clone(), v.clone());
    }
    let mut cells = vec![BTreeMap::new()];
    for (k, vals) in &by_key {
        let mut next = Vec::with_capacity(cells.len() * vals.len());
        for c in &cells {
            for v in vals {
                let mut c2 = c.clone();
                c2.insert(k.clone(), v.clone());
                next.push(c2);
            }
        }
        cells = next;
    }
    cells
}

/// The canonical key of a cell: `a=1,b="x"` (empty for the single cell of an axis-less sweep).
pub fn cell_key(cell: &BTreeMap<String, Value>) -> String {
    cell.iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// Whether the item at `index` is in shard `(k, n)`.
pub fn in_shard(index: usize, shard: Option<(usize, usize)>) -> bool {
    match shard {
        None => true,
        Some((k, n)) => index % n == k - 1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_and_shards_parse() {
        assert_eq!(parse_seeds("0..3").unwrap(), vec![0, 1, 2]);
        assert_eq!(parse_seeds("0..=2").unwrap(), vec![0, 1, 2]);
        assert_eq!(parse_seeds("5, 1").unwrap(), vec![5, 1]);
        assert!(parse_seeds("3..3").is_err());
        assert!(parse_seeds("a").is_err());
        assert!(parse_seeds("1,1").is_err());
        assert_eq!(parse_shard("2/8").unwrap(), (2, 8));
        assert!(parse_shard("0/8").is_err());
        assert!(parse_shard("9/8").is_err());
    }

    #[test]
    fn axes_split_outside_brackets() {
        let (k, v) = parse_axis("params.control.starts=1,3,5").unwrap();
        assert_eq!(k, "control.starts");
        assert_eq!(
            v,
            vec![Value::Integer(1), Value::Integer(3), Value::Integer(5)]
        );
        let (_, v) = parse_axis("t=[1,2],[3,4]").unwrap();
        assert_eq!(v.len(), 2);
        let (_, v) = parse_axis("m=\"a,b\",c").unwrap();
        assert_eq!(
            v,
            vec![Value::String("a,b".into()), Value::String("c".into())]
        );
    }

    #[test]
    fn grid_is_cartesian_in_key_order() {
        let g = grid(&[
            ("b".into(), vec![Value::Integer(1), Value::Integer(2)]),
            (
                "a".into(),
                vec![
                    Value::Boolean(true),
                    Value::Boolean(false),
                    Value::Integer(0),
                ],
            ),
        ]);
        assert_eq!(g.len(), 6);
        assert_eq!(cell_key(&g[0]), "a=true,b=1");
        assert_eq!(cell_key(&g[1]), "a=true,b=2");
        assert_eq!(grid(&[]).len(), 1);
    }

    #[test]
    fn shards_partition_the_items() {
        let n = 3;
        for i in 0..20 {
            let owners: Vec<usize> = (1..=n).filter(|&k| in_shard(i, Some((k, n)))).collect();
            assert_eq!(owners.len(), 1);
        }
    }
}
