/*
 * Computed-torque controller (Truc & Lam 2020, eq. 22) in C against a running armhil-plant:
 *   tau = M(q) (qdd_d + Kd e_dot + Kp e) + C(q, qd) qd + g(q),  e = q_d - q,
 * with the paper's omega_n = [15 15 15 25 25 30], Kd = 2 omega_n, Kp = omega_n^2, tracking
 * eq. 24: q_d,i = A_i sin(2 pi t), A = [2 1.5 1 2.5 2 3].
 *
 * Usage: ctc_controller [PREFIX] [DOMAIN]   (defaults: "default", $ARMHIL_DOMAIN or iceoryx2's)
 * Start it before or after the plant: it waits for the plant, and exits when the plant ends
 * the run (STOPPING) or its process is gone.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "armhil.h"

#define JOINTS 6 /* eq. 24 is the IRB 120's */

int main(int argc, char **argv) {
    const char *prefix = argc > 1 ? argv[1] : "default";
    const char *domain = argc > 2 ? argv[2] : NULL;
    const double amplitude[JOINTS] = {2.0, 1.5, 1.0, 2.5, 2.0, 3.0};
    const double omega_n[JOINTS] = {15.0, 15.0, 15.0, 25.0, 25.0, 30.0};
    const double w = 2.0 * M_PI;

    armhil_model *model = NULL;
    if (armhil_model_load(NULL, &model) != ARMHIL_OK) {
        fprintf(stderr, "ctc_controller: model: %s\n", armhil_last_error());
        return 2;
    }
    armhil_client *client = NULL;
    int rc = armhil_connect(domain, prefix, &client);
    if (rc != ARMHIL_OK) {
        fprintf(stderr, "ctc_controller: %s: %s\n", armhil_strerror(rc), armhil_last_error());
        return 2;
    }
    uint64_t answered = 0;
    for (;;) {
        armhil_state s;
        rc = armhil_wait_state(client, 100000 /* 100 ms */, &s);
        if (rc == ARMHIL_TIMEOUT) continue; /* the plant has not started yet, or is alive */
        if (rc == ARMHIL_E_PLANT_GONE) {
            fprintf(stderr, "ctc_controller: %s\n", armhil_last_error());
            armhil_disconnect(client);
            armhil_model_free(model);
            return 3;
        }
        if (rc != ARMHIL_OK) {
            fprintf(stderr, "ctc_controller: %s: %s\n", armhil_strerror(rc), armhil_last_error());
            break;
        }
        if (s.joints != JOINTS) {
            fprintf(stderr, "ctc_controller: the plant's arm has %u joints; eq. 24 is for %d\n",
                    s.joints, JOINTS);
            break;
        }
        uint64_t started = armhil_now_ns();
        double v[JOINTS], tau[JOINTS];
        for (int i = 0; i < JOINTS; i++) {
            double phase = w * s.sim_time_s;
            double q_d = amplitude[i] * sin(phase);
            double qd_d = amplitude[i] * w * cos(phase);
            double qdd_d = -amplitude[i] * w * w * sin(phase);
            double kp = omega_n[i] * omega_n[i], kd = 2.0 * omega_n[i];
            v[i] = qdd_d + kd * (qd_d - s.qd[i]) + kp * (q_d - s.q[i]);
        }
        armhil_model_inverse_dynamics(model, s.q, s.qd, v, tau);
        rc = armhil_send_torque(client, s.seq, tau, armhil_now_ns() - started);
        if (rc != ARMHIL_OK) {
            fprintf(stderr, "ctc_controller: %s: %s\n", armhil_strerror(rc), armhil_last_error());
            break;
        }
        answered++;
        if (s.flags & ARMHIL_FLAG_STOPPING) {
            fprintf(stderr, "ctc_controller: plant finished the run; answered %llu states\n",
                    (unsigned long long)answered);
            armhil_disconnect(client);
            armhil_model_free(model);
            return 0;
        }
    }
    armhil_disconnect(client);
    armhil_model_free(model);
    return 1;
}
