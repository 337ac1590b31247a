//! Errors for settings that cannot be used.

/// A settings struct holds a value the crate cannot work with.
///
/// Settings are checked once, when a component is built (`RiskIndicator::new`, `PhaseClock::new`,
/// `HeadTracker::new`, `RiskMonitor::new`), so that the per-cycle calls never have to fail.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum SettingsError {
    /// The value must be finite and strictly positive.
    #[error("`{name}` must be finite and > 0, got {value}")]
    NotPositive {
        /// Name of the offending field.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// The value must be finite and non-negative.
    #[error("`{name}` must be finite and >= 0, got {value}")]
    Negative {
        /// Name of the offending field.
        name: &'static str,
        /// The value given.
        value: f64,
    },
}

pub(crate) fn require_positive(name: &'static str, value: f64) -> Result<(), SettingsError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(SettingsError::NotPositive { name, value })
    }
}

pub(crate) fn require_non_negative(name: &'static str, value: f64) -> Result<(), SettingsError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(SettingsError::Negative { name, value })
    }
}
