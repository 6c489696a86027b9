//! Values that passed their component's check: [`Checked<T>`] can only be made by
//! [`Checked::new`], which runs [`Validate::validate`], so code that holds one (the loop's hot
//! paths, a study's run) never checks it again.

use std::ops::Deref;

use serde::Serialize;

/// A value that can check itself (ranges, finiteness, settings that must agree).
pub trait Validate {
    /// What a failed check returns (names the setting to fix).
    type Error;
    /// Checks every setting.
    fn validate(&self) -> Result<(), Self::Error>;
    /// The value as [`Checked`], or the first setting that fails.
    fn checked(self) -> Result<Checked<Self>, Self::Error>
    where
        Self: Sized,
    {
        Checked::new(self)
    }
}

/// A value whose [`Validate::validate`] passed. Read it through `Deref`; change it by taking it
/// out ([`Checked::into_inner`]) and checking the new value.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(transparent)]
pub struct Checked<T>(T);

impl<T: Validate> Checked<T> {
    /// Checks `value`.
    pub fn new(value: T) -> Result<Self, T::Error> {
        value.validate()?;
        Ok(Checked(value))
    }
}

impl<T> Checked<T> {
    /// A part of a value that was checked as a whole (e.g. the planner settings inside checked
    /// agent settings): the caller vouches that the whole's check covers `value`.
    pub(crate) fn part_of_checked(value: T) -> Self {
        Checked(value)
    }

    /// The value, to change and check again.
    pub fn into_inner(self) -> T {
        self.0
    }
}

impl<T> Deref for Checked<T> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.0
    }
}

impl<T> AsRef<T> for Checked<T> {
    fn as_ref(&self) -> &T {
        &self.0
    }
}

/// The default of a type whose default must pass its own check (a broken default is a bug).
impl<T: Validate + Default> Default for Checked<T>
where
    T::Error: std::fmt::Display,
{
    fn default() -> Self {
        match Checked::new(T::default()) {
            Ok(c) => c,
            Err(e) => panic!("the default settings fail their own check: {e}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Default, Clone, PartialEq)]
    struct Positive(f64);
    impl Validate for Positive {
        type Error = String;
        fn validate(&self) -> Result<(), String> {
            if self.0 >= 0.0 {
                Ok(())
            } else {
                Err(format!("{} < 0", self.0))
            }
        }
    }

    #[test]
    fn only_values_that_pass_are_checked() {
        assert_eq!(Positive(1.0).checked().map(|c| c.0 .0), Ok(1.0));
        assert_eq!(Positive(-1.0).checked(), Err("-1 < 0".to_string()));
        let c: Checked<Positive> = Default::default();
        assert_eq!(*c, Positive(0.0));
        assert_eq!(c.into_inner(), Positive(0.0));
    }
}
