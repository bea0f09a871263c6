/*
 * armhil.h -- the armhil wire (ABI v2) and the C API of libarmhil.so.
 *
 * A controller connects to a running armhil-plant, waits for each state, answers with a
 * torque of the same seq, and stops when a state carries ARMHIL_FLAG_STOPPING. The layouts
 * below are those of src/wire/mod.rs (docs/wire.md has the contract); the library speaks
 * iceoryx2 0.10 underneath, so no iceoryx2 headers are needed.
 *
 * Build:  gcc -O2 my_controller.c -I<armhil>/include -L<armhil>/target/release -larmhil \
 *             -Wl,-rpath,<armhil>/target/release -lm
 * Every function returns ARMHIL_OK (0), ARMHIL_TIMEOUT (1) or a negative ARMHIL_E_* code;
 * armhil_last_error() has the message of the last failure on the calling thread.
 */
#ifndef ARMHIL_H
#define ARMHIL_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define ARMHIL_ABI_VERSION 2u
/* The arrays' size: a sample carries 1 to ARMHIL_MAX_JOINTS joints; `joints` says how many
 * count (the plant's arm, fixed for the run). */
#define ARMHIL_MAX_JOINTS 16

/* iceoryx2 type names of the two samples (the version is part of the name). */
#define ARMHIL_STATE_TYPE_NAME "armhil.StateSample.v2"
#define ARMHIL_TORQUE_TYPE_NAME "armhil.TorqueSample.v2"

/* Plant status bits in armhil_state.flags. */
#define ARMHIL_FLAG_RUNNING 1u   /* stepping */
#define ARMHIL_FLAG_FAULTED 2u   /* braked after too many missed deadlines */
#define ARMHIL_FLAG_STOPPING 4u  /* last state of the run: answer it, then exit */
#define ARMHIL_FLAG_LOCKSTEP 8u  /* no deadline: the plant waits for every torque */
#define ARMHIL_FLAG_HANDSHAKE 16u /* answered inside the library; never returned */

/* Return codes. */
#define ARMHIL_OK 0
#define ARMHIL_TIMEOUT 1
#define ARMHIL_E_INVALID_ARGUMENT (-1)
#define ARMHIL_E_INCOMPATIBLE (-2)      /* another ABI version or payload type on the prefix */
#define ARMHIL_E_CONNECT (-3)
#define ARMHIL_E_SECOND_CONTROLLER (-4) /* one controller per prefix */
#define ARMHIL_E_SEND (-5)
#define ARMHIL_E_MODEL (-6)
#define ARMHIL_E_PLANT_GONE (-7)       /* the plant's process died or left */
#define ARMHIL_E_INTERNAL (-99)

/* armhil.StateSample.v2: 296 bytes, published by the plant at the start of period seq. */
typedef struct armhil_state {
    uint32_t abi_version;         /* ARMHIL_ABI_VERSION                          offset 0 */
    uint32_t flags;               /* ARMHIL_FLAG_*                                      4 */
    uint64_t seq;                 /* period index k, from 0                             8 */
    double sim_time_s;            /* k * period, s                                     16 */
    uint64_t publish_time_ns;     /* CLOCK_MONOTONIC at publication                    24 */
    uint32_t joints;              /* joints of the plant's arm, 1..ARMHIL_MAX_JOINTS   32 */
    uint32_t reserved;            /* 0                                                 36 */
    double q[ARMHIL_MAX_JOINTS];  /* measured joint positions, rad (first `joints`)    40 */
    double qd[ARMHIL_MAX_JOINTS]; /* measured joint velocities, rad/s                 168 */
} armhil_state;

/* armhil.TorqueSample.v2: 168 bytes (sent for you by armhil_send_torque). */
typedef struct armhil_torque {
    uint32_t abi_version;         /* ARMHIL_ABI_VERSION                          offset 0 */
    uint32_t flags;               /* the run token (set by the library)                 4 */
    uint64_t seq;                 /* seq of the state answered                          8 */
    uint64_t publish_time_ns;     /* CLOCK_MONOTONIC at publication                    16 */
    uint64_t compute_time_ns;     /* your compute time, reported by the plant          24 */
    uint32_t joints;              /* the state's `joints`, or the torque is not applied 32 */
    uint32_t bridge_wait_us;      /* 0; set by armhil-bridge (docs/remote-controllers.md) 36 */
    double tau[ARMHIL_MAX_JOINTS];/* N m, held over [t_k, t_k + period)                40 */
} armhil_torque;

typedef struct ArmhilClient armhil_client;
typedef struct ArmhilModel armhil_model;

const char *armhil_strerror(int code);
const char *armhil_last_error(void);
uint64_t armhil_now_ns(void);
uint32_t armhil_abi_version(void);

/* Connect on `prefix` in iceoryx2 `domain` (NULL: $ARMHIL_DOMAIN, else iceoryx2's default
 * "iox2_"). The plant may start before or after: connect, then wait. */
int armhil_connect(const char *domain, const char *prefix, armhil_client **out);
/* Wait up to timeout_us for a state newer than the last one returned:
 *   ARMHIL_OK            `out` holds it; one with ARMHIL_FLAG_STOPPING is the last: answer, exit.
 *   ARMHIL_TIMEOUT       nothing new: the plant has not started yet, or it is alive. Wait on.
 *   ARMHIL_E_PLANT_GONE  a plant published on this prefix and its process is gone: exit.
 * (The liveness check runs after 100 ms of silence, not every period. A timeout of 150 ms or
 * more is ended by the library's alarm thread instead of a kernel timer: at its deadline, or
 * 10 ms later if the wake came before the wait was asleep.) */
int armhil_wait_state(armhil_client *client, uint64_t timeout_us, armhil_state *out);
/* Answer state `seq` with tau[joints] (`joints` of the last state returned). Realtime
 * plants wait 500 us by default. */
int armhil_send_torque(armhil_client *client, uint64_t seq, const double *tau, uint64_t compute_time_ns);
/* 1 if the plant's process is alive, 0 if it died or left (slow: not every period). */
int armhil_plant_alive(const armhil_client *client);
void armhil_disconnect(armhil_client *client);

/* The robot model, for model-based controllers: NULL path = the built-in IRB 120. */
int armhil_model_load(const char *path, armhil_model **out);
/* The model's joint count: every array below has that many doubles (check it against the
 * state's `joints`). */
int armhil_model_dof(const armhil_model *model);
/* tau = M(q) qdd + C(q, qd) qd + g(q), N m. */
int armhil_model_inverse_dynamics(armhil_model *model, const double *q, const double *qd, const double *qdd, double *tau);
int armhil_model_gravity(armhil_model *model, const double *q, double *tau);
void armhil_model_free(armhil_model *model);

#ifdef __cplusplus
}
#endif

#endif /* ARMHIL_H */
