//! How the viewer ends when it cannot go on, and the exit status each way gets: a
//! configuration it cannot use is reported before any window opens (2), a missing display or
//! Vulkan driver, or a device lost during the run (3), anything else that stops a run (1).

use std::fmt;

#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Failure {
    /// A flag's value, or a file or port it names, that cannot be used; the message names the
    /// flag.
    Config(String),
    /// No display, no Vulkan driver that can present to it, or the device lost.
    Display(String),
    /// Anything else that ended a run (a log or screenshot that could not be written).
    Run(String),
}

impl Failure {
    /// The process's exit status for it.
    pub fn status(&self) -> i32 {
        match self {
            Failure::Config(_) => 2,
            Failure::Display(_) => 3,
            Failure::Run(_) => 1,
        }
    }

    pub fn message(&self) -> &str {
        match self {
            Failure::Config(m) | Failure::Display(m) | Failure::Run(m) => m,
        }
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.message())
    }
}

impl std::error::Error for Failure {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_kind_has_its_status_and_keeps_its_message() {
        for (f, s) in [
            (Failure::Config("--group: bad".into()), 2),
            (Failure::Display("no display".into()), 3),
            (Failure::Run("log".into()), 1),
        ] {
            assert_eq!(f.status(), s);
            assert_eq!(f.to_string(), f.message());
        }
    }
}
