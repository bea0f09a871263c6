// A joint-space PD with gravity compensation that holds the arm at q = 0, in C++ over the
// same C API (RAII wrappers around the handles).
//
// Usage: hold_controller [PREFIX] [DOMAIN]
#include <array>
#include <cstdio>
#include <memory>

#include "armhil.h"

struct ClientDeleter { void operator()(armhil_client *c) const { armhil_disconnect(c); } };
struct ModelDeleter { void operator()(armhil_model *m) const { armhil_model_free(m); } };

int main(int argc, char **argv) {
    const char *prefix = argc > 1 ? argv[1] : "default";
    const char *domain = argc > 2 ? argv[2] : nullptr;
    armhil_model *raw_model = nullptr;
    if (armhil_model_load(nullptr, &raw_model) != ARMHIL_OK) {
        std::fprintf(stderr, "hold_controller: %s\n", armhil_last_error());
        return 2;
    }
    std::unique_ptr<armhil_model, ModelDeleter> model(raw_model);
    armhil_client *raw_client = nullptr;
    if (int rc = armhil_connect(domain, prefix, &raw_client); rc != ARMHIL_OK) {
        std::fprintf(stderr, "hold_controller: %s: %s\n", armhil_strerror(rc), armhil_last_error());
        return 2;
    }
    std::unique_ptr<armhil_client, ClientDeleter> client(raw_client);
    constexpr int joints = 6;  // the IRB 120's gains
    const std::array<double, joints> kp{400, 600, 300, 40, 30, 1}, kd{40, 60, 25, 2, 1.5, 0.01};
    for (;;) {
        armhil_state s{};
        int rc = armhil_wait_state(client.get(), 100000, &s);
        if (rc == ARMHIL_TIMEOUT) continue;       // the plant has not started yet, or is alive
        if (rc == ARMHIL_E_PLANT_GONE) return 3;  // its process died or left
        if (rc != ARMHIL_OK) return 1;
        if (s.joints != joints) return 2;         // another arm on the plant
        std::array<double, joints> tau{};
        armhil_model_gravity(model.get(), s.q, tau.data());
        for (int i = 0; i < joints; i++) tau[i] += -kp[i] * s.q[i] - kd[i] * s.qd[i];
        if (armhil_send_torque(client.get(), s.seq, tau.data(), 0) != ARMHIL_OK) return 1;
        if (s.flags & ARMHIL_FLAG_STOPPING) return 0;
    }
}
