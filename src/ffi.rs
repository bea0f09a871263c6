//! The C API (`include/armhil.h`): a controller's side of the wire, plus the robot model so
//! that a C controller can compute inverse dynamics. Built into `libarmhil.so` (cdylib).
//!
//! Every function returns an `ARMHIL_*` code; `armhil_last_error()` gives the message of the
//! last failure on the calling thread. No function panics across the boundary.

use std::cell::RefCell;
use std::ffi::{c_char, c_int, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::config;
use crate::control::{Formulation, MathematicalModel};
use crate::dynamics::JointVector;
use crate::timing::monotonic_ns;
use crate::transport::{ControllerEndpoint, PeerState, TransportSetupError, Waiting};
use crate::wire::{self, StateSample, TorqueSample, ABI_VERSION};

pub const ARMHIL_OK: c_int = 0;
pub const ARMHIL_TIMEOUT: c_int = 1;
pub const ARMHIL_E_INVALID_ARGUMENT: c_int = -1;
pub const ARMHIL_E_INCOMPATIBLE: c_int = -2;
pub const ARMHIL_E_CONNECT: c_int = -3;
pub const ARMHIL_E_SECOND_CONTROLLER: c_int = -4;
pub const ARMHIL_E_SEND: c_int = -5;
pub const ARMHIL_E_MODEL: c_int = -6;
pub const ARMHIL_E_PLANT_GONE: c_int = -7;
pub const ARMHIL_E_INTERNAL: c_int = -99;

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

fn fail(code: c_int, message: impl Into<String>) -> c_int {
    let text = message.into().replace('\0', " ");
    LAST_ERROR.with(|e| *e.borrow_mut() = CString::new(text).unwrap_or_default());
    code
}

fn guarded(f: impl FnOnce() -> c_int) -> c_int {
    catch_unwind(AssertUnwindSafe(f))
        .unwrap_or_else(|_| fail(ARMHIL_E_INTERNAL, "internal error (panic caught)"))
}

/// # Safety
/// `s` is NULL or a NUL-terminated string.
unsafe fn string_arg(s: *const c_char, default: &str) -> Result<String, c_int> {
    if s.is_null() {
        return Ok(default.to_string());
    }
    // SAFETY: the caller promises a NUL-terminated string.
    unsafe { CStr::from_ptr(s) }
        .to_str()
        .map(str::to_string)
        .map_err(|_| fail(ARMHIL_E_INVALID_ARGUMENT, "string argument is not UTF-8"))
}

/// A connected controller.
pub struct ArmhilClient {
    endpoint: ControllerEndpoint,
    last_seq: Option<u64>,
    domain: String,
    prefix: String,
    /// CLOCK_MONOTONIC of the last state returned, or of the connection, ns.
    last_state_ns: u64,
    /// CLOCK_MONOTONIC of the last liveness check, ns.
    last_check_ns: u64,
    /// The joints of the last state returned (0: none yet).
    joints: usize,
}

/// Silence after which `armhil_wait_state` asks whether a plant it has seen is still alive
/// (iceoryx2's node list: 0.2 to 2.5 ms, so not every period), ns.
const PLANT_CHECK_AFTER_NS: u64 = 100_000_000;

impl ArmhilClient {
    /// After a timeout: is the plant that published on this prefix gone? Only a plant that
    /// was seen can be gone; one that has not started yet is waited for.
    fn plant_gone(&mut self) -> bool {
        let now = monotonic_ns();
        if !self.endpoint.plant_seen()
            || now - self.last_state_ns < PLANT_CHECK_AFTER_NS
            || now - self.last_check_ns < PLANT_CHECK_AFTER_NS
        {
            return false;
        }
        self.last_check_ns = now;
        let gone = crate::transport::peer_state(&self.domain, &wire::plant_node_name(&self.prefix))
            != PeerState::Alive;
        if gone {
            self.endpoint.cleanup_dead_nodes();
        }
        gone
    }
}

/// Wire state as C sees it (same layout as [`StateSample`]).
pub type ArmhilState = StateSample;

/// Text for a code.
#[no_mangle]
pub extern "C" fn armhil_strerror(code: c_int) -> *const c_char {
    let s: &'static CStr = match code {
        ARMHIL_OK => c"ok",
        ARMHIL_TIMEOUT => c"timeout: no new state",
        ARMHIL_E_INVALID_ARGUMENT => c"invalid argument",
        ARMHIL_E_INCOMPATIBLE => c"incompatible wire (another armhil ABI version or payload type)",
        ARMHIL_E_CONNECT => c"cannot connect",
        ARMHIL_E_SECOND_CONTROLLER => c"another controller is connected on this prefix",
        ARMHIL_E_SEND => c"cannot send",
        ARMHIL_E_MODEL => c"robot model error",
        ARMHIL_E_PLANT_GONE => c"the plant died or left",
        _ => c"internal error",
    };
    s.as_ptr()
}

/// The message of the last failure on this thread (empty if none). Valid until the next call
/// on this thread.
#[no_mangle]
pub extern "C" fn armhil_last_error() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}

/// CLOCK_MONOTONIC, ns.
#[no_mangle]
pub extern "C" fn armhil_now_ns() -> u64 {
    monotonic_ns()
}

/// The wire ABI version this library speaks.
#[no_mangle]
pub extern "C" fn armhil_abi_version() -> u32 {
    ABI_VERSION
}

/// Connects a controller on `prefix` in iceoryx2 `domain` (NULL: iceoryx2's default).
///
/// # Safety
/// `domain` is NULL or a C string, `prefix` a C string, `out` a valid pointer.
#[no_mangle]
pub unsafe extern "C" fn armhil_connect(
    domain: *const c_char,
    prefix: *const c_char,
    out: *mut *mut ArmhilClient,
) -> c_int {
    guarded(|| {
        if out.is_null() || prefix.is_null() {
            return fail(ARMHIL_E_INVALID_ARGUMENT, "prefix and out must not be NULL");
        }
        // SAFETY: checked for NULL; the caller promises C strings.
        let (domain, prefix) = match unsafe {
            (
                string_arg(domain, &crate::transport::domain_from_env()),
                string_arg(prefix, ""),
            )
        } {
            (Ok(d), Ok(p)) => (d, p),
            (Err(c), _) | (_, Err(c)) => return c,
        };
        match ControllerEndpoint::open(&domain, &prefix, 0, None) {
            Ok(endpoint) => {
                let now = monotonic_ns();
                let client = Box::new(ArmhilClient {
                    endpoint,
                    last_seq: None,
                    domain,
                    prefix,
                    last_state_ns: now,
                    last_check_ns: now,
                    joints: 0,
                });
                // SAFETY: `out` is valid per the contract.
                unsafe { *out = Box::into_raw(client) };
                ARMHIL_OK
            }
            Err(e) => {
                let code = match &e {
                    TransportSetupError::IncompatibleWire { .. } => ARMHIL_E_INCOMPATIBLE,
                    TransportSetupError::SecondController { .. } => ARMHIL_E_SECOND_CONTROLLER,
                    TransportSetupError::BadPrefix(_) => ARMHIL_E_INVALID_ARGUMENT,
                    _ => ARMHIL_E_CONNECT,
                };
                fail(code, e.to_string())
            }
        }
    })
}

/// Waits up to `timeout_us` for a state newer than the last one returned.
///
/// - `ARMHIL_OK`: `out` holds the state; one with `ARMHIL_FLAG_STOPPING` is the last of the run.
/// - `ARMHIL_TIMEOUT`: nothing new yet; the plant has not started, or it is alive (keep waiting).
/// - `ARMHIL_E_PLANT_GONE`: a plant published on this prefix and its process is gone (died or
///   ended without a STOPPING state reaching us); checked after 100 ms of silence.
///
/// # Safety
/// `client` comes from `armhil_connect`; `out` is valid.
#[no_mangle]
pub unsafe extern "C" fn armhil_wait_state(
    client: *mut ArmhilClient,
    timeout_us: u64,
    out: *mut ArmhilState,
) -> c_int {
    guarded(|| {
        if client.is_null() || out.is_null() {
            return fail(ARMHIL_E_INVALID_ARGUMENT, "client and out must not be NULL");
        }
        // SAFETY: valid per the contract.
        let client = unsafe { &mut *client };
        let wait = client.endpoint.wait_state(
            client.last_seq,
            monotonic_ns() + timeout_us * 1000,
            Waiting::Sleep,
        );
        match wait.sample {
            Some((s, _)) => match s.check("this library", None) {
                Err(mismatch) => fail(ARMHIL_E_INCOMPATIBLE, mismatch.to_string()),
                Ok(()) => {
                    client.last_seq = Some(s.seq);
                    client.joints = s.joint_count();
                    client.last_state_ns = monotonic_ns();
                    // SAFETY: valid per the contract.
                    unsafe { *out = s };
                    ARMHIL_OK
                }
            },
            None if client.plant_gone() => fail(
                ARMHIL_E_PLANT_GONE,
                format!(
                    "the plant on prefix {:?} is gone (its process died or left)",
                    client.prefix
                ),
            ),
            None => ARMHIL_TIMEOUT,
        }
    })
}

/// Sends the torque answering state `seq` (N m): one value per joint of the plant's arm
/// (`joints` of the last state `armhil_wait_state` returned).
///
/// # Safety
/// `client` comes from `armhil_connect`; `tau` points to that many doubles.
#[no_mangle]
pub unsafe extern "C" fn armhil_send_torque(
    client: *mut ArmhilClient,
    seq: u64,
    tau: *const f64,
    compute_time_ns: u64,
) -> c_int {
    guarded(|| {
        if client.is_null() || tau.is_null() {
            return fail(ARMHIL_E_INVALID_ARGUMENT, "client and tau must not be NULL");
        }
        // SAFETY: valid per the contract.
        let client = unsafe { &mut *client };
        if client.joints == 0 {
            return fail(
                ARMHIL_E_INVALID_ARGUMENT,
                "no state received yet: the joint count comes with the first state",
            );
        }
        // SAFETY: `tau` holds one double per joint of the last state.
        let tau = unsafe { doubles(tau, client.joints) };
        let sample = TorqueSample::answer(seq, tau, compute_time_ns);
        match client.endpoint.publish_torque(sample) {
            Ok(()) => ARMHIL_OK,
            Err(e) => fail(ARMHIL_E_SEND, e.to_string()),
        }
    })
}

/// 1 if the plant on the client's prefix is alive, 0 if it died or is absent.
///
/// # Safety
/// `client` comes from `armhil_connect`.
#[no_mangle]
pub unsafe extern "C" fn armhil_plant_alive(client: *const ArmhilClient) -> c_int {
    guarded(|| {
        if client.is_null() {
            return fail(ARMHIL_E_INVALID_ARGUMENT, "client must not be NULL");
        }
        // SAFETY: valid per the contract.
        let client = unsafe { &*client };
        (crate::transport::peer_state(&client.domain, &wire::plant_node_name(&client.prefix))
            == PeerState::Alive) as c_int
    })
}

/// Disconnects and frees the client (NULL is ignored).
///
/// # Safety
/// `client` comes from `armhil_connect` and is not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn armhil_disconnect(client: *mut ArmhilClient) {
    if !client.is_null() {
        // SAFETY: ownership returns to Rust exactly once.
        let _ = catch_unwind(AssertUnwindSafe(|| drop(unsafe { Box::from_raw(client) })));
    }
}

/// The controller-side model of any joint count, seen through slices: what the C API's
/// model handle does with a [`MathematicalModel<N>`] (recursive formulation).
pub trait SliceModel {
    /// Joints, N.
    fn dof(&self) -> usize;
    /// `tau = M(q) qdd + C(q, qd) qd + g(q)` (RNEA), N m; every slice has `dof()` entries.
    fn inverse_dynamics(&mut self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]);
    /// `tau = g(q)`, N m.
    fn gravity(&mut self, q: &[f64], tau: &mut [f64]);
}

impl<const N: usize> SliceModel for MathematicalModel<N> {
    fn dof(&self) -> usize {
        N
    }

    fn inverse_dynamics(&mut self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
        let v = |x: &[f64]| JointVector::<N>::from_column_slice(x);
        let result = MathematicalModel::inverse_dynamics(self, &v(q), &v(qd), &v(qdd));
        tau.copy_from_slice(result.as_slice());
    }

    fn gravity(&mut self, q: &[f64], tau: &mut [f64]) {
        let result = MathematicalModel::gravity(self, &JointVector::<N>::from_column_slice(q));
        tau.copy_from_slice(result.as_slice());
    }
}

/// The C API's model handle: a [`MathematicalModel`] of the file's joint count.
pub struct ArmhilModel(Box<dyn SliceModel>);

/// Loads a robot description (.toml or .urdf, 1 to 16 joints); NULL loads the built-in
/// IRB 120. `armhil_model_dof` tells its joint count.
///
/// # Safety
/// `path` is NULL or a C string; `out` is valid.
#[no_mangle]
pub unsafe extern "C" fn armhil_model_load(
    path: *const c_char,
    out: *mut *mut ArmhilModel,
) -> c_int {
    guarded(|| {
        if out.is_null() {
            return fail(ARMHIL_E_INVALID_ARGUMENT, "out must not be NULL");
        }
        let description = if path.is_null() {
            Ok(config::irb120_description())
        } else {
            // SAFETY: the caller promises a C string.
            match unsafe { string_arg(path, "") } {
                Ok(p) => config::load_description(std::path::Path::new(&p)),
                Err(c) => return c,
            }
        };
        let description = match description {
            Ok(d) => d,
            Err(e) => return fail(ARMHIL_E_MODEL, e.to_string()),
        };
        let dof = description.dof();
        let model: Result<Box<dyn SliceModel>, String> = crate::with_dof!(dof, N => {
            description
                .into_model::<N>()
                .map(|m| Box::new(MathematicalModel::new(m, Formulation::Recursive)) as Box<dyn SliceModel>)
                .map_err(|e| format!("{}: {}", e.field, e.reason))
        }, else Err(format!("{dof} joints (the C API handles 1 to {})", crate::dispatch::MAX_DOF)));
        match model {
            Ok(m) => {
                // SAFETY: `out` is valid per the contract.
                unsafe { *out = Box::into_raw(Box::new(ArmhilModel(m))) };
                ARMHIL_OK
            }
            Err(e) => fail(ARMHIL_E_MODEL, e),
        }
    })
}

/// The model's joint count (the length of every array the model functions take), or a
/// negative error code.
///
/// # Safety
/// `model` comes from `armhil_model_load`.
#[no_mangle]
pub unsafe extern "C" fn armhil_model_dof(model: *const ArmhilModel) -> c_int {
    guarded(|| {
        if model.is_null() {
            return fail(ARMHIL_E_INVALID_ARGUMENT, "model must not be NULL");
        }
        // SAFETY: valid per the contract.
        unsafe { &*model }.0.dof() as c_int
    })
}

/// `n` doubles at `p` (checked for NULL by the caller).
///
/// # Safety
/// `p` points to `n` doubles.
unsafe fn doubles<'a>(p: *const f64, n: usize) -> &'a [f64] {
    // SAFETY: per the function's contract.
    unsafe { std::slice::from_raw_parts(p, n) }
}

/// Inverse dynamics `tau = M(q) qdd + C(q, qd) qd + g(q)` (RNEA), N m.
///
/// # Safety
/// `model` comes from `armhil_model_load`; the arrays hold `armhil_model_dof(model)` doubles.
#[no_mangle]
pub unsafe extern "C" fn armhil_model_inverse_dynamics(
    model: *mut ArmhilModel,
    q: *const f64,
    qd: *const f64,
    qdd: *const f64,
    tau: *mut f64,
) -> c_int {
    guarded(|| {
        if model.is_null() || q.is_null() || qd.is_null() || qdd.is_null() || tau.is_null() {
            return fail(ARMHIL_E_INVALID_ARGUMENT, "NULL argument");
        }
        // SAFETY: valid per the contract; every array holds dof doubles.
        unsafe {
            let m = &mut (*model).0;
            let n = m.dof();
            m.inverse_dynamics(
                doubles(q, n),
                doubles(qd, n),
                doubles(qdd, n),
                std::slice::from_raw_parts_mut(tau, n),
            );
        }
        ARMHIL_OK
    })
}

/// Gravity torque `g(q)`, N m.
///
/// # Safety
/// `model` comes from `armhil_model_load`; the arrays hold `armhil_model_dof(model)` doubles.
#[no_mangle]
pub unsafe extern "C" fn armhil_model_gravity(
    model: *mut ArmhilModel,
    q: *const f64,
    tau: *mut f64,
) -> c_int {
    guarded(|| {
        if model.is_null() || q.is_null() || tau.is_null() {
            return fail(ARMHIL_E_INVALID_ARGUMENT, "NULL argument");
        }
        // SAFETY: valid per the contract; both arrays hold dof doubles.
        unsafe {
            let m = &mut (*model).0;
            let n = m.dof();
            m.gravity(doubles(q, n), std::slice::from_raw_parts_mut(tau, n));
        }
        ARMHIL_OK
    })
}

/// Frees a model (NULL is ignored).
///
/// # Safety
/// `model` comes from `armhil_model_load` and is not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn armhil_model_free(model: *mut ArmhilModel) {
    if !model.is_null() {
        // SAFETY: ownership returns to Rust exactly once.
        drop(unsafe { Box::from_raw(model) });
    }
}
