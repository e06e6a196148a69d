use std::fmt;

/// Every failure the core reports. The Python layer maps `InvalidArgument` to `ValueError`,
/// `Unsupported` to `TypeError` and `Device` to `rrm.DeviceError`.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// A caller passed a value that cannot be used; the message says which and why.
    InvalidArgument(String),
    /// An operation this kind of object does not have (a report pushed into a source made
    /// without a report descriptor).
    Unsupported(String),
    /// No usable adapter, a lost device, or a GPU operation that failed.
    Device(String),
}

pub type Result<T> = std::result::Result<T, Error>;

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidArgument(m) | Error::Unsupported(m) | Error::Device(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for Error {}

pub(crate) fn invalid(msg: impl Into<String>) -> Error {
    Error::InvalidArgument(msg.into())
}

/// Fails unless every component is finite; `what` names the argument in the message.
pub(crate) fn check_finite(what: &str, v: &[f32]) -> Result<()> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(invalid(format!("{what} must be finite, got {v:?}")))
    }
}
