//! The grid of a sweep: `--seeds`, `--shard`, the `--set key=v1,v2` axes, their cartesian
//! product and the cells' canonical keys.

use std::collections::{BTreeMap, BTreeSet};

use toml::Value;

use crate::experiment::overrides;
use crate::experiment::{check_bound, check_seed, ExperimentError, Result};
use crate::util::limits;

/// Parses `--seeds`: a half-open range `0..8`, an inclusive `0..=7`, a list `1,2,5`, or one seed.
/// At most [`limits::MAX_SEEDS`] distinct seeds, each at most [`limits::MAX_SEED`] (checked
/// before anything is allocated).
pub fn parse_seeds(s: &str) -> Result<Vec<u64>> {
    let arg = s.to_string();
    let bad = |reason: &str| ExperimentError::BadSeeds {
        arg: arg.clone(),
        reason: reason.to_string(),
    };
    let shape =
        "expected a range `0..8` (half-open), `0..=7`, or a list `1,2,5` of whole numbers >= 0";
    let num = |x: &str| x.trim().parse::<u64>().map_err(|_| bad(shape));
    let count_bound = |n: u128| {
        check_bound(
            "--seeds (number of seeds)",
            n,
            "MAX_SEEDS",
            limits::MAX_SEEDS as u128,
            "each seed is a whole run of the study",
        )
    };
    let s = s.trim();
    let range = if let Some((a, b)) = s.split_once("..=") {
        Some((num(a)?, num(b)?, true))
    } else if let Some((a, b)) = s.split_once("..") {
        Some((num(a)?, num(b)?, false))
    } else {
        None
    };
    let seeds: Vec<u64> = match range {
        Some((a, b, inclusive)) => {
            let end = b as u128 + u128::from(inclusive);
            let n = end.saturating_sub(a as u128);
            if n == 0 {
                return Err(bad("the range is empty"));
            }
            count_bound(n)?;
            check_seed("--seeds", (end - 1) as u64)?;
            (a..=(end - 1) as u64).collect()
        }
        None => {
            let parts: Vec<&str> = s.split(',').collect();
            count_bound(parts.len() as u128)?;
            let seeds = parts.iter().map(|x| num(x)).collect::<Result<Vec<_>>>()?;
            for &x in &seeds {
                check_seed("--seeds", x)?;
            }
            seeds
        }
    };
    let set: BTreeSet<_> = seeds.iter().collect();
    if set.len() != seeds.len() {
        return Err(bad("lists a seed twice"));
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
    for (i, v) in vals.iter().enumerate() {
        if vals[..i].contains(v) {
            return Err(ExperimentError::InvalidKey {
                origin: "--set".into(),
                key: format!("params.{key}"),
                reason: format!(
                    "the axis lists `{v}` twice (`{arg}`): each value once, or its cells and seeds would be counted twice"
                ),
            });
        }
    }
    Ok((key, vals))
}

/// The axes by key (the sweep refuses a key given twice before this).
pub fn axes_by_key(axes: &[(String, Vec<Value>)]) -> BTreeMap<String, Vec<Value>> {
    let mut by_key: BTreeMap<String, Vec<Value>> = BTreeMap::new();
    for (k, v) in axes {
        by_key.insert(k.clone(), v.clone());
    }
    by_key
}

/// The number of cells of the grid, checked against [`limits::MAX_SWEEP_CELLS`] before the grid
/// is built.
pub fn grid_size(axes: &[(String, Vec<Value>)]) -> Result<usize> {
    let n = axes_by_key(axes)
        .values()
        .fold(1u128, |n, v| n.saturating_mul(v.len() as u128));
    check_bound(
        "sweep grid (cells: the product of the axes' lengths)",
        n,
        "MAX_SWEEP_CELLS",
        limits::MAX_SWEEP_CELLS as u128,
        "every cell is resolved and checked before anything runs, then runs every seed",
    )?;
    Ok(n as usize)
}

/// The grid: the cartesian product of the axes, keys in sorted order. Each cell maps key →
/// value.
pub fn grid(axes: &[(String, Vec<Value>)]) -> Vec<BTreeMap<String, Value>> {
    let by_key = axes_by_key(axes);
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
        assert_eq!(
            parse_seeds("9223372036854775807").unwrap(),
            vec![i64::MAX as u64]
        );
        for huge in [
            "0..=18446744073709551615",
            "0..100000000",
            "9223372036854775808",
            "9223372036854775800..=9223372036854775808",
        ] {
            let e = parse_seeds(huge).unwrap_err().to_string();
            assert!(e.contains("MAX_SEED"), "{huge}: {e}");
        }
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
        let e = parse_axis("count=2,2").unwrap_err().to_string();
        assert!(e.contains("twice") && e.contains("params.count"), "{e}");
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
