//! From a joint count known at run time (a loaded robot file) to code generic over a const
//! joint count `N` (fixed-size vectors and matrices, no heap in the loops).

/// Calls `$body` with the const `$n` bound to the run-time joint count `$dof` (1 to 16 joints, [`crate::wire::MAX_JOINTS`]),
/// or evaluates `$fallback` for any other count:
/// `with_dof!(robot.dof(), N => run::<N>(robot), else Err(too_many))`.
#[macro_export]
macro_rules! with_dof {
    ($dof:expr, $n:ident => $body:expr, else $fallback:expr) => {
        match $dof {
            1 => {
                const $n: usize = 1;
                $body
            }
            2 => {
                const $n: usize = 2;
                $body
            }
            3 => {
                const $n: usize = 3;
                $body
            }
            4 => {
                const $n: usize = 4;
                $body
            }
            5 => {
                const $n: usize = 5;
                $body
            }
            6 => {
                const $n: usize = 6;
                $body
            }
            7 => {
                const $n: usize = 7;
                $body
            }
            8 => {
                const $n: usize = 8;
                $body
            }
            9 => {
                const $n: usize = 9;
                $body
            }
            10 => {
                const $n: usize = 10;
                $body
            }
            11 => {
                const $n: usize = 11;
                $body
            }
            12 => {
                const $n: usize = 12;
                $body
            }
            13 => {
                const $n: usize = 13;
                $body
            }
            14 => {
                const $n: usize = 14;
                $body
            }
            15 => {
                const $n: usize = 15;
                $body
            }
            16 => {
                const $n: usize = 16;
                $body
            }
            _ => $fallback,
        }
    };
}

/// The joint counts [`with_dof!`] handles: 1 to this.
pub const MAX_DOF: usize = 16;
