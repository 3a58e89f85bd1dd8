//! What every call of the C ABI returns.

/// The result of a call. Outputs are written only on `FLEXDAE_OK`.
// the variants are named as C code reads them in the header
#[allow(non_camel_case_types)]
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlexdaeStatus {
    /// Done.
    FLEXDAE_OK = 0,
    /// A pointer that must not be NULL was NULL.
    FLEXDAE_NULL_ARGUMENT = 1,
    /// A number is out of range or not finite (the sample time, the order, a
    /// reference, a guess).
    FLEXDAE_INVALID_ARGUMENT = 2,
    /// The model refused the parameter values.
    FLEXDAE_INVALID_PARAMETERS = 3,
    /// No rest state at the first reference near the guess.
    FLEXDAE_NO_REST_STATE = 4,
    /// The step failed; the feedforward is as it was before the call (its
    /// last error says why).
    FLEXDAE_STEP_FAILED = 5,
    /// An output buffer is too small.
    FLEXDAE_BUFFER_TOO_SMALL = 6,
    /// A bug: the library panicked, and the call was stopped at the boundary.
    FLEXDAE_PANIC = 7,
    /// The robot is not minimum phase at the first reference (its zero
    /// dynamics have an unstable pole): no causal feedforward exists, and the
    /// steps would diverge. Its torques come from the stable inversion
    /// (`flexdae ffw --noncausal`) instead.
    FLEXDAE_NOT_MINIMUM_PHASE = 8,
    /// The preview solver cannot be built at the first reference: the
    /// internal dynamics linearised there do not split into a stable and an
    /// unstable part at this sample time and order (the order makes a
    /// decaying internal mode grow or misses an unstable zero; order 0 picks
    /// one that does not), or the
    /// outputs do not decouple.
    FLEXDAE_NO_STABLE_INVERSION = 9,
    /// What was asked is not known for this robot: the preview solver's
    /// deflection check where the arm's stiffness at rest is singular.
    FLEXDAE_NOT_AVAILABLE = 10,
}
