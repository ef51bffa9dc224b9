// MuJoCo's C API, one sample at a time, timed per quantity (a peer of `lagdyn bench`).
// The model is the binary MJB that reference/native.py saves from Python MuJoCo's MjModel.
//
//   mujoco_bench MODEL.mjb STATES.bin BATCH REPEATS VALUES_OUT.bin CHECK_SAMPLES
//
// STATES.bin: BATCH records of (qpos[nq], qvel[nv], qacc[nv], tau[nv]) as float64.
// Prints "name median_ns_per_sample"; writes, for the first CHECK_SAMPLES samples, the dense M,
// the bias C + G (qfrc_bias), G (qfrc_bias at q̇ = 0), mj_inverse's τ and mj_forward's q̈.
#include <mujoco/mujoco.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec * 1e9 + t.tv_nsec;
}

static int cmp(const void* a, const void* b) {
  double x = *(const double*)a, y = *(const double*)b;
  return (x > y) - (x < y);
}

static const mjModel* m;
static mjData* d;
static double *raw, *full;
static int nq, nv, rec;

static void set_state(int b, int with_vel) {
  const double* r = raw + (size_t)b * rec;
  mju_copy(d->qpos, r, nq);
  if (with_vel) mju_copy(d->qvel, r + nq, nv); else mju_zero(d->qvel, nv);
}

static void mass(int b) {  // M: positions, composite inertia, dense copy
  set_state(b, 0);
  mj_kinematics(m, d);
  mj_comPos(m, d);
  mj_makeM(m, d);
  mj_fullM(m, d, full);
}

static void bias(int b) {  // C + G: RNE without the acceleration term
  set_state(b, 1);
  mj_kinematics(m, d);
  mj_comPos(m, d);
  mj_comVel(m, d);
  mj_rne(m, d, 0, d->qfrc_bias);
}

static void gravity(int b) {  // G: the same at q̇ = 0
  set_state(b, 0);
  mj_kinematics(m, d);
  mj_comPos(m, d);
  mj_comVel(m, d);
  mj_rne(m, d, 0, d->qfrc_bias);
}

static void inverse(int b) {  // τ = M q̈ + C + G
  set_state(b, 1);
  mju_copy(d->qacc, raw + (size_t)b * rec + nq + nv, nv);
  mj_inverse(m, d);
}

static void forward(int b) {  // q̈ = M⁻¹ (τ − C − G)
  set_state(b, 1);
  mju_copy(d->qfrc_applied, raw + (size_t)b * rec + nq + 2 * nv, nv);
  mj_forward(m, d);
}

int main(int argc, char** argv) {
  if (argc != 7) {
    fprintf(stderr, "usage: mujoco_bench MODEL STATES BATCH REPEATS VALUES_OUT CHECK_SAMPLES\n");
    return 2;
  }
  char err[1000] = "";
  mjModel* model = mj_loadModel(argv[1], NULL);
  if (!model) { fprintf(stderr, "cannot load %s\n", argv[1]); return 2; }
  m = model;
  d = mj_makeData(m);
  int B = atoi(argv[3]), R = atoi(argv[4]), K = atoi(argv[6]);
  nq = m->nq; nv = m->nv; rec = nq + 3 * nv;
  raw = malloc(sizeof(double) * (size_t)B * rec);
  full = malloc(sizeof(double) * nv * nv);
  FILE* f = fopen(argv[2], "rb");
  if (!f || fread(raw, sizeof(double), (size_t)B * rec, f) != (size_t)B * rec) {
    fprintf(stderr, "short states file\n");
    return 2;
  }
  fclose(f);
  (void)err;
  const char* names[] = {"mj_fullM", "qfrc_bias", "qfrc_bias_gravity", "mj_inverse", "mj_forward"};
  void (*algos[])(int) = {mass, bias, gravity, inverse, forward};
  const int A = 5;
  double* times = malloc(sizeof(double) * A * R);
  for (int r = 0; r < R; ++r) {
    for (int k = 0; k < A; ++k) {
      int i = (k + r) % A;  // rotate the order each repeat
      double t0 = now_ns();
      for (int b = 0; b < B; ++b) algos[i](b);
      times[i * R + r] = (now_ns() - t0) / B;
    }
  }
  for (int i = 0; i < A; ++i) {
    qsort(times + i * R, R, sizeof(double), cmp);
    printf("%s %.6g\n", names[i], times[i * R + R / 2]);
  }
  FILE* out = fopen(argv[5], "wb");
  for (int b = 0; b < K && b < B; ++b) {
    mass(b);
    fwrite(full, sizeof(double), nv * nv, out);
    bias(b);
    fwrite(d->qfrc_bias, sizeof(double), nv, out);
    gravity(b);
    fwrite(d->qfrc_bias, sizeof(double), nv, out);
    inverse(b);
    fwrite(d->qfrc_inverse, sizeof(double), nv, out);
    forward(b);
    fwrite(d->qacc, sizeof(double), nv, out);
  }
  fclose(out);
  mj_deleteData(d);
  mj_deleteModel(model);
  return 0;
}
