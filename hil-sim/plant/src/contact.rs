//! The one-sided spring-damper shared by every contact of the plants: a
//! wall or spring pressed by the tool, and the tool mount pulled by the
//! arm. It pushes (or pulls) only while engaged and never reverses.

/// Force of a spring `k` (N/m) and damper `c` (Ns/m) engaged by `depth_m`
/// at rate `rate_m_s` (both positive into the spring), N, >= 0; zero while
/// not engaged (`depth_m <= 0`) and when the damper would pull.
pub fn spring_damper_one_sided(k: f64, c: f64, depth_m: f64, rate_m_s: f64) -> f64 {
    if depth_m <= 0.0 {
        return 0.0;
    }
    (k * depth_m + c * rate_m_s).max(0.0)
}
