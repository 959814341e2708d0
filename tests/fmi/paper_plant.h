/* The paper's loop plant, x' = xdot, xdot' = f - k u (the built-in loop with k = 1), with an
   output y = x and an output yf = x + u that an input reaches directly (feedthrough).
   Storage: v[0] x, v[1] xdot, v[2] der(x), v[3] der(xdot), v[4] u, v[5] f, v[6] k, v[7] y,
   v[8] yf, v[9..10] w (a parameter array the equations do not use). FMI 2 value references are these offsets;
   FMI 3 declares x as an array of 2. */
#define NV 11
#define NX 2
#define STATE0 0
#define DER0 2
static const double kStart[NV] = {1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.0, 0.0};
static void model_eval(double t, double* v) {
  (void)t;
  v[2] = v[1];
  v[3] = v[5] - v[6] * v[4];
  v[7] = v[0];
  v[8] = v[0] + v[4];
}
/* FMI 3: value reference, offset, element count (vr 0 is time). */
static const unsigned kVars3[][3] = {{1, 0, 2}, {2, 2, 2}, {3, 4, 1}, {4, 5, 1},
                                     {5, 6, 1}, {6, 7, 1}, {7, 8, 1}, {8, 9, 2}};
#define NVARS3 8
