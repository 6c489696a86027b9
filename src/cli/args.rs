//! Value parsers of the numeric flags. Each flag accepts anything that starts with `-` as its
//! value (`allow_hyphen_values`), so `--seed -1` reaches its parser instead of clap's
//! "unexpected argument '-1'", and the parser's message gives the range: clap prints
//! `error: invalid value '-1' for '--seed <SEED>': <message>` on one line.

use sensorimotor::util::limits;

/// A seed of `run` and `babble`: a whole number in `[0, MAX_SEED]` (seeds are recorded in TOML,
/// whose integers are signed 64-bit).
pub fn seed(s: &str) -> Result<u64, String> {
    let range = format!(
        "a seed is a whole number in 0..={0} (MAX_SEED = {0}: seeds are recorded in TOML, whose integers are signed 64-bit)",
        limits::MAX_SEED
    );
    match s.trim().parse::<u64>() {
        Ok(v) if v <= limits::MAX_SEED => Ok(v),
        _ => Err(range),
    }
}

/// `--jobs`: a thread count in `1..=MAX_JOBS`.
pub fn jobs(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(v) if (1..=limits::MAX_JOBS).contains(&v) => Ok(v),
        _ => Err(format!(
            "a thread count is a whole number in 1..={0} (MAX_JOBS = {0}: more threads than cores only slow a run down)",
            limits::MAX_JOBS
        )),
    }
}

/// `--profile`: `ours` or `paper`.
pub fn profile(s: &str) -> Result<sensorimotor::experiment::profile::Profile, String> {
    s.trim().parse().map_err(|e| format!("{e}"))
}

/// `babble --samples`: a count in `1..=MAX_BABBLE_SAMPLES`.
pub fn babble_samples(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(v) if (1..=limits::MAX_BABBLE_SAMPLES).contains(&v) => Ok(v),
        _ => Err(format!(
            "a sample count is a whole number in 1..={0} (MAX_BABBLE_SAMPLES = {0}: each sample is one control period of simulation, see the bounds table of docs/FORMATS.md for its cost; babble in several files with other --seed values)",
            limits::MAX_BABBLE_SAMPLES
        )),
    }
}

/// `--control-period-s`: seconds in `(0, MAX_CONTROL_PERIOD_S]` (whether it is a whole number of
/// the model's timesteps is checked when the model is loaded).
pub fn control_period_s(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= limits::MAX_CONTROL_PERIOD_S => Ok(v),
        _ => Err(format!(
            "control_period_s is a number of seconds in (0, {0}] (MAX_CONTROL_PERIOD_S = {0}; the paper's is 0.5)",
            limits::MAX_CONTROL_PERIOD_S
        )),
    }
}

/// `--payload-kg`: kilograms in `[0, PAYLOAD_MAX_KG]`.
pub fn payload_kg(s: &str) -> Result<f64, String> {
    let max = sensorimotor::env::PAYLOAD_MAX_KG;
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && (0.0..=max).contains(&v) => Ok(v),
        _ => Err(format!(
            "a payload is a mass in kg in [0, {max}] (the PR2's gripper grasps up to 1.7 kg)"
        )),
    }
}

/// `--resamples` of `compare` and `plot`: a count in `MIN_RESAMPLES..=MAX_BOOTSTRAP_RESAMPLES`.
pub fn resamples(s: &str) -> Result<usize, String> {
    let (lo, hi) = (
        sensorimotor::util::stats::MIN_RESAMPLES,
        limits::MAX_BOOTSTRAP_RESAMPLES,
    );
    match s.trim().parse::<usize>() {
        Ok(v) if (lo..=hi).contains(&v) => Ok(v),
        _ => Err(format!(
            "a resample count is a whole number in {lo}..={hi} (a percentile interval needs at least {lo}; MAX_BOOTSTRAP_RESAMPLES = {hi}: each resample draws one value per seed, for every arm and quantity compared)"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn negative_and_out_of_range_values_name_the_range() {
        for bad in ["-1", "1e3", "x", ""] {
            assert!(seed(bad).unwrap_err().contains("0..="), "{bad}");
            assert!(jobs(bad).unwrap_err().contains("1..=256"), "{bad}");
            assert!(babble_samples(bad).unwrap_err().contains("1..="), "{bad}");
            assert!(
                control_period_s(bad).unwrap_err().contains("(0, 10]"),
                "{bad}"
            );
        }
        assert!(payload_kg("-1").unwrap_err().contains("[0, 2]"));
        assert!(payload_kg("nan").is_err());
        assert!(control_period_s("inf").is_err());
        assert!(jobs("0").is_err());
        assert!(babble_samples("0").is_err());
        assert_eq!(seed("7"), Ok(7));
        assert_eq!(jobs("2"), Ok(2));
        assert_eq!(control_period_s("0.5"), Ok(0.5));
        assert_eq!(payload_kg("0"), Ok(0.0));
    }
}
