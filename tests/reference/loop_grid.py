"""The test grid of loop files for loop_check.py: each loop written as a file, with its
linearisation worked out here (analytically, and the tables' slopes from the values this
script writes), never read back from hybridsim.

Each entry: name, the file's JSON (tables inline), the LoopCase pieces A, B, C, J at the
operating point, and the frames to check (s).
"""

import math

import mpmath as mp


def _grid(lo, step, count):
    return [lo + step * i for i in range(count)]


def _cell(axis, v):
    """The cell [axis[i], axis[i+1]] holding v (v strictly inside)."""
    for i in range(len(axis) - 1):
        if axis[i] < v < axis[i + 1]:
            return i
    raise ValueError("operating point %r on a breakpoint or outside the table" % v)


def slope_1d(axis, vals, v):
    i = _cell(axis, v)
    return (vals[i + 1] - vals[i]) / (axis[i + 1] - axis[i])


def value_1d(axis, vals, v):
    i = _cell(axis, v)
    t = (v - axis[i]) / (axis[i + 1] - axis[i])
    return vals[i] + t * (vals[i + 1] - vals[i])


def bilinear(ax, ay, vals, x, y):
    """Value and (d/dx, d/dy) of the bilinear interpolation of vals[i][j] at (x, y)."""
    i, j = _cell(ax, x), _cell(ay, y)
    hx, hy = ax[i + 1] - ax[i], ay[j + 1] - ay[j]
    tx, ty = (x - ax[i]) / hx, (y - ay[j]) / hy
    f00, f01, f10, f11 = vals[i][j], vals[i][j + 1], vals[i + 1][j], vals[i + 1][j + 1]
    v = f00 * (1 - tx) * (1 - ty) + f10 * tx * (1 - ty) + f01 * (1 - tx) * ty + f11 * tx * ty
    dx = ((f10 - f00) * (1 - ty) + (f11 - f01) * ty) / hx
    dy = ((f01 - f00) * (1 - tx) + (f11 - f10) * tx) / hy
    return v, dx, dy


def table1(name, inp, axis, vals):
    return {"name": name, "inputs": [inp], "breakpoints": [axis], "values": vals, "extrapolation": "linear"}


def table2(name, inps, ax, ay, vals):
    return {"name": name, "inputs": inps, "breakpoints": [ax, ay], "values": vals, "extrapolation": "linear"}


def linear_pair(a, zeta, name="lin-pair"):
    """The paper's loop as a file: one 2-D table F(x, v) = a^2 x + 2 zeta a v (linear, so
    its slopes are exact)."""
    ax, av = [-4.0, 0.3, 4.0], [-40.0, 0.7, 40.0]
    vals = [[a * a * x + 2 * zeta * a * v for v in av] for x in ax]
    spec = {
        "name": name,
        "states": [{"name": "x", "initial": 1.0}, {"name": "v"}],
        "A": [[0, 1], [0, 0]],
        "channels": [{"name": "x", "state": "x"}, {"name": "v", "state": "v"}],
        "functions": [{"dac": {"v": -1}, "table": table2("F", ["x", "v"], ax, av, vals)}],
    }
    return spec, [[0, 1], [0, 0]], [[0], [-1]], [[1, 0], [0, 1]], [[a * a, 2 * zeta * a]]


def two_tables(a1, z1, a2, z2):
    """Two coupled second-order loops, each spring and damper one 2-D table (linear)."""
    A = [[0, 1, 0, 0], [0, 0, 4.0, 0], [0, 0, 0, 1], [40.0, 0, 0, 0]]
    fns, J = [], []
    for k, (a, z) in enumerate(((a1, z1), (a2, z2)), start=1):
        ax, av = [-4.0, 0.1, 4.0], [-10 * a, 0.3, 10 * a]
        vals = [[a * a * x + 2 * z * a * v for v in av] for x in ax]
        fns.append({"dac": {"v%d" % k: -1}, "table": table2("F%d" % k, ["x%d" % k, "v%d" % k], ax, av, vals)})
    J = [[a1 * a1, 2 * z1 * a1, 0, 0], [0, 0, a2 * a2, 2 * z2 * a2]]
    spec = {
        "name": "two-tables",
        "states": [{"name": "x1", "initial": 1.0}, {"name": "v1"}, {"name": "x2", "initial": 1.0}, {"name": "v2"}],
        "A": A,
        "channels": [{"name": n, "state": n} for n in ("x1", "v1", "x2", "v2")],
        "functions": fns,
    }
    B = [[0, 0], [-1, 0], [0, 0], [0, -1]]
    C = [[1 if i == j else 0 for j in range(4)] for i in range(4)]
    return spec, A, B, C, J


def four_tables():
    """Two coupled loops, each spring and each damper its own nonlinear 1-D table,
    linearised at the origin by the slope of the cell holding 0."""
    axis = _grid(-3.05, 0.1, 62)
    springs = [lambda x: 9.0 * x + 0.8 * x**3, lambda x: 150.0 * x - 20.0 * x**3]
    dampers = [lambda v: 0.9 * v + 0.2 * v * abs(v), lambda v: 2.0 * v + 0.1 * v**3]
    fns, slopes = [], []
    vaxis = _grid(-30.05, 1.0, 62)
    for k in range(2):
        xs = [springs[k](x) for x in axis]
        vs = [dampers[k](v) for v in vaxis]
        fns.append({"dac": {"v%d" % (k + 1): -1}, "table": table1("K%d" % (k + 1), "x%d" % (k + 1), axis, xs)})
        fns.append({"dac": {"v%d" % (k + 1): -1}, "table": table1("D%d" % (k + 1), "v%d" % (k + 1), vaxis, vs)})
        slopes.append((slope_1d(axis, xs, 0.0), slope_1d(vaxis, vs, 0.0)))
    A = [[0, 1, 0, 0], [0, 0, 2.0, 0], [0, 0, 0, 1], [5.0, 0, 0, 0]]
    spec = {
        "name": "four-tables",
        "states": [{"name": "x1", "initial": 0.5}, {"name": "v1"}, {"name": "x2"}, {"name": "v2"}],
        "A": A,
        "channels": [{"name": n, "state": n} for n in ("x1", "v1", "x2", "v2")],
        "functions": fns,
    }
    B = [[0, 0, 0, 0], [-1, -1, 0, 0], [0, 0, 0, 0], [0, 0, -1, -1]]
    C = [[1 if i == j else 0 for j in range(4)] for i in range(4)]
    J = [[slopes[0][0], 0, 0, 0], [0, slopes[0][1], 0, 0], [0, 0, slopes[1][0], 0], [0, 0, 0, slopes[1][1]]]
    return spec, A, B, C, J


G_AXIS = _grid(-4.0, 0.05, 161)
G_VALS = [-0.5 * math.tanh(x) for x in G_AXIS]


def stiff_linear(p):
    """A pendulum-like pair with a fast analog actuator y' = -p (y - G(x)), G the table
    of -0.5 tanh(x), linear patch, at the origin: the spread of the modes is ~p."""
    A = [[0, 1, 0], [-1, -0.3, 1], [0, 0, -p]]
    spec = {
        "name": "stiff-lin-%g" % p,
        "states": [{"name": "x", "initial": 0.1}, {"name": "v"}, {"name": "y"}],
        "A": A,
        "channels": [{"name": "x", "state": "x"}],
        "functions": [{"dac": {"y": p}, "table": table1("G", "x", [a + 0.025 for a in G_AXIS], G_VALS)}],
    }
    g = slope_1d([a + 0.025 for a in G_AXIS], G_VALS, 0.0)
    return spec, A, [[0], [0], [p]], [[1, 0, 0]], [[g]]


def stiff_equations(p):
    """The issue's stiff loop as equations: x' = v, v' = -0.3 v - sin(x) + y + 0.2,
    y' = -p (y - G(x)), trimmed by the product's solve; the reference solves
    sin x = 0.2 + G(x) (G interpolated as written) itself."""
    spec = {
        "name": "stiff-eq-%g" % p,
        "states": [{"name": "x", "initial": 0.1}, {"name": "v"}, {"name": "y"}],
        "parameters": {"p": p},
        "equations": {"x": "v", "v": "-0.3*v - sin(x) + y + 0.2", "y": "-p*(y - G)"},
        "channels": [{"name": "x", "state": "x"}],
        "functions": [{"name": "G", "table": table1("G", "x", G_AXIS, G_VALS)}],
    }
    # The cell of the trim: solve the linear piece exactly.
    i = _cell(G_AXIS, 0.134)
    k = (G_VALS[i + 1] - G_VALS[i]) / (G_AXIS[i + 1] - G_AXIS[i])
    c = G_VALS[i] - k * G_AXIS[i]
    x0 = float(mp.findroot(lambda x: mp.sin(x) - 0.2 - (k * x + c), 0.134))
    assert G_AXIS[i] < x0 < G_AXIS[i + 1]
    A = [[0, 1, 0], [-math.cos(x0), -0.3, 1], [0, 0, -p]]
    return spec, A, [[0], [0], [p]], [[1, 0, 0]], [[k]]


def three_state():
    """The issue's 3-state loop: v' = -0.6 v - 4 sin(x) + 2 a, actuator a' = (U - a)/0.05,
    U a 2-D table of the error e = -x and v; trimmed where -4 sin x + 2 U(-x, 0) = 0."""
    ae, av = _grid(-2.05, 0.3, 15), _grid(-4.1, 0.5, 17)
    vals = [[1.5 * math.tanh(e) - 0.4 * v for v in av] for e in ae]
    spec = {
        "name": "three-state",
        "states": [{"name": "x", "initial": 0.3}, {"name": "v"}, {"name": "a"}],
        "equations": {"x": "v", "v": "-0.6*v - 4*sin(x) + 2*a", "a": "(U - a)/0.05"},
        "channels": [{"name": "e", "reads": "-x"}, {"name": "v", "state": "v"}],
        "functions": [{"name": "U", "table": table2("U", ["e", "v"], ae, av, vals)}],
    }
    # U(e, 0) is linear on the cell holding e = 0: solve that piece.
    u0, de, _ = bilinear(ae, av, vals, 0.0, 0.0)
    x0 = float(mp.findroot(lambda x: -4 * mp.sin(x) + 2 * (u0 - de * x), 0.0))
    _, de, dv = bilinear(ae, av, vals, -x0, 0.0)
    A = [[0, 1, 0], [-4 * math.cos(x0), -0.6, 2], [0, 0, -20.0]]
    return spec, A, [[0], [0], [20.0]], [[-1, 0, 0], [0, 1, 0]], [[de, dv]]


def van_der_pol():
    """An unstable operating point: x' = v, v' = -x + D(x, v), D = 0.1 (1 - x^2) v + 0.02 x
    tabulated, held at the origin ("trim": {"at"}): a growing continuous pair."""
    ax, av = _grid(-3.1, 0.25, 26), _grid(-3.1, 0.25, 26)
    vals = [[0.1 * (1 - x * x) * v + 0.02 * x for v in av] for x in ax]
    spec = {
        "name": "vdp",
        "states": [{"name": "x", "initial": 0.1}, {"name": "v"}],
        "equations": {"x": "v", "v": "-x + D"},
        "trim": {"at": {"x": 0, "v": 0}},
        "channels": [{"name": "x", "state": "x"}, {"name": "v", "state": "v"}],
        "functions": [{"name": "D", "table": table2("D", ["x", "v"], ax, av, vals)}],
    }
    _, dx, dv = bilinear(ax, av, vals, 0.0, 0.0)
    return spec, [[0, 1], [-1, 0]], [[0], [1]], [[1, 0], [0, 1]], [[dx, dv]]


def loops():
    """(name, spec, A, B, C, J, frames) of the grid."""
    out = []

    def add(made, frames):
        spec, A, B, C, J = made
        out.append((spec["name"], spec, A, B, C, J, frames))

    a = 2 * math.pi
    add(linear_pair(a, 0.3), [0.002, 0.02, 0.08])
    add(linear_pair(a, 0.95, "lin-pair-split"), [0.01, 0.1, 0.2])  # a pair that splits (no updating) at the larger frames
    add(two_tables(a, 0.2, 12 * a, 0.1), [0.0005, 0.003])
    add(four_tables(), [0.004, 0.02])
    add(stiff_linear(1e3), [1e-4, 3e-3])
    add(stiff_linear(1e6), [1e-7, 2e-6])
    add(stiff_equations(1220.0), [1e-3, 8e-3, 0.04])
    add(stiff_equations(1.2e6), [2e-7, 1e-3])
    add(three_state(), [0.01, 0.0631])
    add(van_der_pol(), [0.01, 0.2])
    return out
