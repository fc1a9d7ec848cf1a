/* The plain C reference of the runtime controller step (modal_runtime::kernel::predictor_step):
 * dense loops over row-major matrices, the same order of operations:
 *   u = clamp(-K x, u_min, u_max); e = y - Cd x - Dd u; x <- Ad x + Bd u + Ld e.
 * benches/build.rs compiles this file twice through the `cc` crate, at -O3 and at
 * -O3 -ffast-math (SUFFIX o3 and fast), for f64 and f32 at the sizes below
 * (states NX = 2 modes, sensors NY, actuators NU), with the compiler's default
 * target (x86-64 baseline, as the Rust bench is built). */

#define PASTE(p, t, nx, ny, nu, s) p##t##_##nx##_##ny##_##nu##_##s
#define NAME(p, t, nx, ny, nu, s) PASTE(p, t, nx, ny, nu, s)

#define DENSE_STEP(T, TN, NX, NY, NU)                                                               \
  void NAME(dense_step_, TN, NX, NY, NU, SUFFIX)(                                                   \
      const T *restrict ad, const T *restrict bd, const T *restrict ld, const T *restrict cd,       \
      const T *restrict dd, const T *restrict k, const T *restrict u_min, const T *restrict u_max,  \
      T *restrict x, const T *restrict y, T *restrict u) {                                         \
    T e[NY], xn[NX];                                                                                \
    for (int i = 0; i < NU; i++) {                                                                  \
      T s = 0;                                                                                      \
      for (int j = 0; j < NX; j++) s -= k[i * NX + j] * x[j];                                       \
      if (s > u_max[i]) s = u_max[i];                                                               \
      if (s < u_min[i]) s = u_min[i];                                                               \
      u[i] = s;                                                                                     \
    }                                                                                               \
    for (int i = 0; i < NY; i++) {                                                                  \
      T s = y[i];                                                                                   \
      for (int j = 0; j < NX; j++) s -= cd[i * NX + j] * x[j];                                      \
      for (int j = 0; j < NU; j++) s -= dd[i * NU + j] * u[j];                                      \
      e[i] = s;                                                                                     \
    }                                                                                               \
    for (int i = 0; i < NX; i++) {                                                                  \
      T s = 0;                                                                                      \
      for (int j = 0; j < NX; j++) s += ad[i * NX + j] * x[j];                                      \
      for (int j = 0; j < NU; j++) s += bd[i * NU + j] * u[j];                                      \
      for (int j = 0; j < NY; j++) s += ld[i * NY + j] * e[j];                                      \
      xn[i] = s;                                                                                    \
    }                                                                                               \
    for (int i = 0; i < NX; i++) x[i] = xn[i];                                                      \
  }

/* (modes, sensors, actuators) = (1,1,1), (2,2,2), (10,4,4), (50,10,10). */
#define SIZES(T, TN)            \
  DENSE_STEP(T, TN, 2, 1, 1)    \
  DENSE_STEP(T, TN, 4, 2, 2)    \
  DENSE_STEP(T, TN, 20, 4, 4)   \
  DENSE_STEP(T, TN, 100, 10, 10)

SIZES(double, f64)
SIZES(float, f32)
