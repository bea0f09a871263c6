/* MuJoCo's side of the work-precision bench (benches/work_precision.rs builds and runs it).
 *
 * The reference's open-loop scenario (tests/data/traj_a_open_loop.csv) on MuJoCo's own model
 * of the same URDF: frictionless, no armature, no contacts, no joint limits, gravity 9.807,
 * tau(t) = g(q(t)) + A sin(2 pi t). g(q) is MuJoCo's gravity compensation (gravcomp = 1,
 * computed by the pipeline at every evaluation, RK4 stages included); the sinusoid is set in
 * mjcb_control from d->time, i.e. at every evaluation MuJoCo makes: each RK4 stage, once per
 * step for Euler and implicitfast.
 *
 *   open_loop URDF INTEGRATOR DT REPEATS TRAJECTORY_CSV
 *
 * INTEGRATOR: euler | implicitfast | rk4; DT in s. Simulates 2 s REPEATS times from rest and
 * prints "ns_per_run MEDIAN MIN" (wall time of one 2 s run, mj_step calls only); the first run's
 * q at every 1 ms is written to TRAJECTORY_CSV as "t,q1..q6". */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <mujoco/mujoco.h>

static const double AMPLITUDE[6] = {2.0, 2.0, 1.0, 0.2, 0.2, 0.02};

static void sinusoid(const mjModel* m, mjData* d) {
  for (int j = 0; j < m->nv && j < 6; j++)
    d->qfrc_applied[j] = AMPLITUDE[j] * sin(2.0 * M_PI * d->time);
}

static double now_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec * 1e9 + t.tv_nsec;
}

static int compare(const void* a, const void* b) {
  double x = *(const double*)a, y = *(const double*)b;
  return (x > y) - (x < y);
}

int main(int argc, char** argv) {
  if (argc != 6) {
    fprintf(stderr, "usage: %s URDF euler|implicitfast|rk4 DT REPEATS TRAJECTORY_CSV\n",
            argv[0]);
    return 2;
  }
  char error[1000] = "";
  mjSpec* spec = mj_parseXML(argv[1], NULL, error, sizeof error);
  if (!spec) {
    fprintf(stderr, "%s: %s\n", argv[1], error);
    return 1;
  }
  /* Gravity compensation is set on the spec: the compiler counts the bodies that have it,
     and the pipeline skips it when that count is 0 (setting mjModel.body_gravcomp after
     compiling does nothing). */
  for (mjsElement* e = mjs_firstElement(spec, mjOBJ_BODY); e; e = mjs_nextElement(spec, e))
    mjs_asBody(e)->gravcomp = 1.0;
  mjModel* m = mj_compile(spec, NULL);
  if (!m) {
    fprintf(stderr, "%s: %s\n", argv[1], mjs_getError(spec));
    return 1;
  }
  if (m->nv != 6) {
    fprintf(stderr, "%s: %ld degrees of freedom, expected 6\n", argv[1], (long)m->nv);
    return 1;
  }
  if (!strcmp(argv[2], "euler"))
    m->opt.integrator = mjINT_EULER;
  else if (!strcmp(argv[2], "implicitfast"))
    m->opt.integrator = mjINT_IMPLICITFAST;
  else if (!strcmp(argv[2], "rk4"))
    m->opt.integrator = mjINT_RK4;
  else {
    fprintf(stderr, "integrator: '%s' is not euler, implicitfast or rk4\n", argv[2]);
    return 2;
  }
  double dt = atof(argv[3]);
  int repeats = atoi(argv[4]);
  long steps_per_ms = lround(1e-3 / dt);
  if (!(dt > 0) || fabs(steps_per_ms * dt - 1e-3) > 1e-15 || repeats < 1) {
    fprintf(stderr, "DT must divide 1 ms and REPEATS be >= 1 (got %s, %s)\n", argv[3], argv[4]);
    return 2;
  }
  m->opt.timestep = dt;
  m->opt.gravity[0] = m->opt.gravity[1] = 0.0;
  m->opt.gravity[2] = -9.807;
  m->opt.disableflags |= mjDSBL_CONTACT | mjDSBL_LIMIT | mjDSBL_CONSTRAINT;
  for (int j = 0; j < m->njnt; j++) {
    m->jnt_limited[j] = 0;
    m->dof_armature[j] = 0.0;
    m->dof_damping[j] = 0.0;
    m->dof_frictionloss[j] = 0.0;
  }
  mjcb_control = sinusoid;

  mjData* d = mj_makeData(m);
  FILE* out = fopen(argv[5], "w");
  if (!out) {
    perror(argv[5]);
    return 1;
  }
  double* wall = malloc(sizeof(double) * repeats);
  for (int r = 0; r < repeats; r++) {
    mj_resetData(m, d);
    if (r == 0) fprintf(out, "t,q1,q2,q3,q4,q5,q6\n0,0,0,0,0,0,0\n");
    double start = now_ns();
    for (int k = 1; k <= 2000; k++) {
      for (long s = 0; s < steps_per_ms; s++) mj_step(m, d);
      if (r == 0) { /* the first run writes the samples and is not timed (REPEATS > 1) */
        fprintf(out, "%.3f", k * 1e-3);
        for (int j = 0; j < 6; j++) fprintf(out, ",%.17g", d->qpos[j]);
        fprintf(out, "\n");
      }
    }
    wall[r] = now_ns() - start;
  }
  fclose(out);
  int first = repeats > 1 ? 1 : 0;
  qsort(wall + first, repeats - first, sizeof(double), compare);
  printf("ns_per_run %.0f %.0f\n", wall[first + (repeats - first) / 2], wall[first]);
  mj_deleteData(d);
  mj_deleteModel(m);
  mj_deleteSpec(spec);
  free(wall);
  return 0;
}
