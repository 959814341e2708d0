/* A nonlinear plant (a hardening spring with damping), x' = v, v' = f - u - c x^3 - d v;
   tests/fmi/duffing-equations.json is the same plant as loop-file equations.
   Storage: v[0] x, v[1] v, v[2] der(x), v[3] der(v), v[4] u, v[5] f, v[6] c, v[7] d. */
#define NV 8
#define NX 2
#define STATE0 0
#define DER0 2
static const double kStart[NV] = {1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.2};
static void model_eval(double t, double* v) {
  (void)t;
  v[2] = v[1];
  v[3] = v[5] - v[4] - v[6] * (v[0] * v[0] * v[0]) - v[7] * v[1];
}
static const unsigned kVars3[][3] = {{1, 0, 1}, {2, 1, 1}, {3, 2, 1}, {4, 3, 1},
                                     {5, 4, 1}, {6, 5, 1}, {7, 6, 1}, {8, 7, 1}};
#define NVARS3 8
