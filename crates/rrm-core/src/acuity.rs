//! The acuity limit: the minimum angle of resolution (MAR) grows linearly with eccentricity,
//! MAR(e) = OMEGA0 + SLOPE * e (Weymouth 1958; the form and constants of Guenter, Finch, Drucker,
//! Tan and Snyder, "Foveated 3D Graphics", SIGGRAPH Asia 2012). One model for the whole crate:
//! the perceptual physics' gap limit and the eccentricity-graded refresh rates
//! (schedule/rates.rs) both read it.

/// Foveal MAR in degrees: 1/48 degree (1.25 arc minutes), Guenter et al.'s omega_0.
pub const OMEGA0_DEG: f32 = 1.0 / 48.0;
/// Degrees of MAR per degree of eccentricity: 0.022 (1.32 arc minutes per degree), the
/// conservative end of the 1.32-1.65 arcmin/deg Guenter et al.'s user study found.
pub const SLOPE: f32 = 0.022;

/// The smallest visual angle, in degrees, seen at `eccentricity_deg` from the gaze.
pub fn mar_deg(eccentricity_deg: f32) -> f32 {
    OMEGA0_DEG + SLOPE * eccentricity_deg.max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grows_linearly_from_the_foveal_value() {
        assert_eq!(mar_deg(0.0), OMEGA0_DEG);
        assert_eq!(mar_deg(-3.0), OMEGA0_DEG, "no eccentricity below zero");
        // 20 degrees out: 1.25' + 20 * 1.32' = 27.65 arc minutes.
        assert!((mar_deg(20.0) * 60.0 - 27.65).abs() < 1e-3);
    }
}
