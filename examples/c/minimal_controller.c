/* The smallest complete armhil controller in C: computed torque that holds the arm where
 * it starts (q = 0), tau = M(q) (-Kp q - Kd qd) + C(q, qd) qd + g(q), Kp = 100, Kd = 20.
 * Start it before or after the plant. Usage: minimal_controller [PREFIX] */
#include <stdio.h>

#include "armhil.h"

int main(int argc, char **argv) {
    armhil_client *c;
    armhil_model *m;
    if (armhil_model_load(NULL, &m) != ARMHIL_OK            /* NULL: the built-in IRB 120 */
        || armhil_connect(NULL, argc > 1 ? argv[1] : "default", &c) != ARMHIL_OK) {
        fprintf(stderr, "%s\n", armhil_last_error());    /* NULL domain: $ARMHIL_DOMAIN */
        return 2;
    }
    const int n = armhil_model_dof(m);                      /* joints of the model */
    int rc;
    for (;;) {
        armhil_state s;
        rc = armhil_wait_state(c, 100000, &s);              /* 100 ms */
        if (rc == ARMHIL_TIMEOUT) continue;                 /* not started yet, or alive */
        if (rc != ARMHIL_OK) break;                         /* ARMHIL_E_PLANT_GONE, ... */
        if ((int)s.joints != n) {                           /* another arm on the plant */
            fprintf(stderr, "the plant has %u joints, the model %d\n", s.joints, n);
            rc = ARMHIL_E_INCOMPATIBLE;
            break;
        }
        double v[ARMHIL_MAX_JOINTS], tau[ARMHIL_MAX_JOINTS];
        for (int i = 0; i < n; i++) v[i] = -100.0 * s.q[i] - 20.0 * s.qd[i];
        armhil_model_inverse_dynamics(m, s.q, s.qd, v, tau);
        rc = armhil_send_torque(c, s.seq, tau, 0);
        if (rc != ARMHIL_OK || (s.flags & ARMHIL_FLAG_STOPPING)) break;
    }
    if (rc != ARMHIL_OK) fprintf(stderr, "%s: %s\n", armhil_strerror(rc), armhil_last_error());
    armhil_disconnect(c);
    armhil_model_free(m);
    return rc == ARMHIL_OK ? 0 : 3;
}
