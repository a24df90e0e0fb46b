"""Butcher tableaux of the explicit Runge-Kutta pairs the simulator offers.

Each :class:`Tableau` holds an embedded pair with a polynomial dense output written
in one form for every method, so that the step (:func:`hybrid.rk.rk_step`) and the
dense output (:func:`hybrid.rk.dense_state`) are the same code for all of them:

    y(t + theta*h) = y + h * sum_j theta**(j+1) * sum_s dense[s, j] * K[s]

where K[s] are the stage derivatives.  Stage ``n_main`` is always f(t + h, y_new)
(first same as last); stages after it exist only for the dense output.

* ``dopri5``: Dormand-Prince 5(4) with its 4th-order dense output (Hairer, Norsett,
  Wanner, *Solving ODEs I*, II.5-II.6; as scipy.integrate.RK45).  7 stages, 6 new
  derivative evaluations per step.
* ``dop853``: Dormand-Prince 8(5,3) with its 7th-order dense output (Hairer's
  DOP853, as scipy.integrate.DOP853).  16 stages, 15 new evaluations per step, but
  at tight tolerances (rtol <= 1e-7) several times fewer steps than dopri5, which
  is what a batch simulator pays for: its cost is per step, not per evaluation.
  The dense output's nested form (in powers of theta and 1 - theta) is expanded
  once, exactly in rationals, into the monomial form above.
"""
from __future__ import annotations

__all__ = ["Tableau", "DOPRI5", "DOP853", "METHODS"]

from dataclasses import dataclass
from fractions import Fraction

import numpy as np


@dataclass(frozen=True)
class Tableau:
    """An embedded explicit Runge-Kutta pair with dense output.

    Attributes
    ----------
    name : str
    c : (s,) nodes of all s stages.
    a : s rows of {column: coefficient}, the nonzero entries of the stage matrix
        (row 0 empty).
    b : (n_main,) weights of the solution.
    error : (r, n_main + 1) weights of the error estimates: one row (the difference
        of the pair, RMS norm) or two (DOP853's 5th- and 3rd-order estimates, combined
        as in Hairer's code).
    dense : (s, p) monomial dense-output weights (see the module docstring).
    error_order : int
        Order of the error estimate; the step size changes as norm**(-1/(order+1)).
    n_main : int
        Stages of the step proper; stage ``n_main`` is f(t + h, y_new).
    """

    name: str
    c: np.ndarray
    a: tuple[dict[int, float], ...]
    b: np.ndarray
    error: np.ndarray
    dense: np.ndarray
    error_order: int
    n_main: int

    @property
    def stages(self) -> int:
        """All stages, the dense-output ones included."""
        return len(self.c)

    @property
    def evaluations(self) -> int:
        """New derivative evaluations per step (the first stage is reused)."""
        return self.stages - 1


# ----------------------------------------------------------------- dopri5
_DOPRI5_C = (0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0)
_DOPRI5_A = (
    {},
    {0: 1 / 5},
    {0: 3 / 40, 1: 9 / 40},
    {0: 44 / 45, 1: -56 / 15, 2: 32 / 9},
    {0: 19372 / 6561, 1: -25360 / 2187, 2: 64448 / 6561, 3: -212 / 729},
    {0: 9017 / 3168, 1: -355 / 33, 2: 46732 / 5247, 3: 49 / 176, 4: -5103 / 18656},
    {0: 35 / 384, 2: 500 / 1113, 3: 125 / 192, 4: -2187 / 6784, 5: 11 / 84})
_DOPRI5_B = (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84)
_DOPRI5_E = (-71 / 57600, 0.0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40)
_DOPRI5_DENSE = (
    (1.0, -8048581381 / 2820520608, 8663915743 / 2820520608,
     -12715105075 / 11282082432),
    (0.0, 0.0, 0.0, 0.0),
    (0.0, 131558114200 / 32700410799, -68118460800 / 10900136933,
     87487479700 / 32700410799),
    (0.0, -1754552775 / 470086768, 14199869525 / 1410260304,
     -10690763975 / 1880347072),
    (0.0, 127303824393 / 49829197408, -318862633887 / 49829197408,
     701980252875 / 199316789632),
    (0.0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844),
    (0.0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423))

DOPRI5 = Tableau(name="dopri5", c=np.array(_DOPRI5_C), a=_DOPRI5_A,
                 b=np.array(_DOPRI5_B), error=np.array([_DOPRI5_E]),
                 dense=np.array(_DOPRI5_DENSE), error_order=4, n_main=6)


# ----------------------------------------------------------------- dop853
# Coefficients of Hairer's DOP853 (as in scipy.integrate._ivp.dop853_coefficients).
_DOP853_C = (
    0.0, 0.05260015195876773, 0.0789002279381516, 0.1183503419072274,
    0.2816496580927726, 0.3333333333333333, 0.25, 0.3076923076923077,
    0.6512820512820513, 0.6, 0.8571428571428571, 1.0, 1.0, 0.1, 0.2,
    0.7777777777777778,)

# Row s of the stage matrix, as {column: coefficient} (rows 13-15: the dense stages).
_DOP853_A = (
    {},
    {0: 0.05260015195876773},
    {0: 0.0197250569845379, 1: 0.0591751709536137},
    {0: 0.02958758547680685, 2: 0.08876275643042054},
    {0: 0.2413651341592667, 2: -0.8845494793282861, 3: 0.924834003261792},
    {0: 0.037037037037037035, 3: 0.17082860872947386, 4: 0.12546768756682242},
    {0: 0.037109375, 3: 0.17025221101954405, 4: 0.06021653898045596, 5: -0.017578125},
    {0: 0.03709200011850479, 3: 0.17038392571223998, 4: 0.10726203044637328,
     5: -0.015319437748624402, 6: 0.008273789163814023},
    {0: 0.6241109587160757, 3: -3.3608926294469414, 4: -0.868219346841726,
     5: 27.59209969944671, 6: 20.154067550477894, 7: -43.48988418106996},
    {0: 0.47766253643826434, 3: -2.4881146199716677, 4: -0.590290826836843,
     5: 21.230051448181193, 6: 15.279233632882423, 7: -33.28821096898486,
     8: -0.020331201708508627},
    {0: -0.9371424300859873, 3: 5.186372428844064, 4: 1.0914373489967295,
     5: -8.149787010746927, 6: -18.52006565999696, 7: 22.739487099350505,
     8: 2.4936055526796523, 9: -3.0467644718982196},
    {0: 2.273310147516538, 3: -10.53449546673725, 4: -2.0008720582248625,
     5: -17.9589318631188, 6: 27.94888452941996, 7: -2.8589982771350235,
     8: -8.87285693353063, 9: 12.360567175794303, 10: 0.6433927460157636},
    {0: 0.054293734116568765, 5: 4.450312892752409, 6: 1.8915178993145003,
     7: -5.801203960010585, 8: 0.3111643669578199, 9: -0.1521609496625161,
     10: 0.20136540080403034, 11: 0.04471061572777259},
    {0: 0.056167502283047954, 6: 0.25350021021662483, 7: -0.2462390374708025,
     8: -0.12419142326381637, 9: 0.15329179827876568, 10: 0.00820105229563469,
     11: 0.007567897660545699, 12: -0.008298},
    {0: 0.03183464816350214, 5: 0.028300909672366776, 6: 0.053541988307438566,
     7: -0.05492374857139099, 10: -0.00010834732869724932, 11: 0.0003825710908356584,
     12: -0.00034046500868740456, 13: 0.1413124436746325},
    {0: -0.42889630158379194, 5: -4.697621415361164, 6: 7.683421196062599,
     7: 4.06898981839711, 8: 0.3567271874552811, 12: -0.0013990241651590145,
     13: 2.9475147891527724, 14: -9.15095847217987})

_DOP853_B = (
    0.054293734116568765, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003,
    -5.801203960010585, 0.3111643669578199, -0.1521609496625161, 0.20136540080403034,
    0.04471061572777259,)

_DOP853_E5 = (
    0.01312004499419488, 0.0, 0.0, 0.0, 0.0, -1.2251564463762044, -0.4957589496572502,
    1.6643771824549864, -0.35032884874997366, 0.3341791187130175, 0.08192320648511571,
    -0.022355307863886294, 0.0,)

_DOP853_E3 = (
    -0.18980075407240762, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003,
    -5.801203960010585, -0.4226823213237919, -0.1521609496625161, 0.20136540080403034,
    0.02265179219836082, 0.0,)

_DOP853_D = (
    (
        -8.428938276109013, 0.0, 0.0, 0.0, 0.0, 0.5667149535193777,
        -3.0689499459498917, 2.38466765651207, 2.117034582445028, -0.871391583777973,
        2.2404374302607883, 0.6315787787694688, -0.08899033645133331,
        18.148505520854727, -9.194632392478356, -4.436036387594894,),
    (
        10.427508642579134, 0.0, 0.0, 0.0, 0.0, 242.28349177525817, 165.20045171727028,
        -374.5467547226902, -22.113666853125306, 7.733432668472264,
        -30.674084731089398, -9.332130526430229, 15.697238121770845,
        -31.139403219565178, -9.35292435884448, 35.81684148639408,),
    (
        19.985053242002433, 0.0, 0.0, 0.0, 0.0, -387.0373087493518,
        -189.17813819516758, 527.8081592054236, -11.57390253995963, 6.8812326946963,
        -1.0006050966910838, 0.7777137798053443, -2.778205752353508,
        -60.19669523126412, 84.32040550667716, 11.99229113618279,),
    (
        -25.69393346270375, 0.0, 0.0, 0.0, 0.0, -154.18974869023643,
        -231.5293791760455, 357.6391179106141, 93.40532418362432, -37.45832313645163,
        104.0996495089623, 29.8402934266605, -43.53345659001114, 96.32455395918828,
        -39.17726167561544, -149.72683625798564,))


def _dop853_dense() -> np.ndarray:
    """Monomial weights (16, 7) of DOP853's dense output.

    Hairer's interpolant is, with x = theta and F_i = h * sum_s G[i, s] K[s],
    y(x) = y + x (F0 + (1-x) (F1 + x (F2 + (1-x) (F3 + x (F4 + (1-x) (F5 + x F6)))))),
    F0 = y_new - y, F1 = h f - F0, F2 = 2 F0 - h (f + f_new), F3..F6 = h D K.
    The polynomial in x is expanded in exact rationals of the float coefficients and
    rounded once.
    """
    s = len(_DOP853_C)
    b = [Fraction(v) for v in _DOP853_B] + [Fraction(0)] * (s - len(_DOP853_B))
    unit = [[Fraction(int(i == j)) for j in range(s)] for i in range(s)]
    G = [b,
         [u - v for u, v in zip(unit[0], b)],
         [2 * v - u - w for v, u, w in zip(b, unit[0], unit[12])]]
    G += [[Fraction(v) for v in row] for row in _DOP853_D]
    # Polynomials in x as coefficient lists (index = power), innermost first.
    poly = [[Fraction(0)] * s for _ in range(8)]
    poly[0] = G[6]
    factors = ["x", "1-x", "x", "1-x", "x", "1-x", "x"]   # applied after F6, F5, ..., F0
    for i, f in zip(range(6, -1, -1), factors):
        if i < 6:
            poly[0] = [p + g for p, g in zip(poly[0], G[i])]
        shifted = [[Fraction(0)] * s] + poly[:-1]
        if f == "x":
            poly = shifted
        else:
            poly = [[p - q for p, q in zip(pa, pb)] for pa, pb in zip(poly, shifted)]
    return np.array([[float(poly[j + 1][k]) for j in range(7)] for k in range(s)])


DOP853 = Tableau(name="dop853", c=np.array(_DOP853_C), a=_DOP853_A,
                 b=np.array(_DOP853_B), error=np.array([_DOP853_E5, _DOP853_E3]),
                 dense=_dop853_dense(), error_order=7, n_main=12)

#: The methods by their names in the file's ``simulation.method``.
METHODS: dict[str, Tableau] = {t.name: t for t in (DOPRI5, DOP853)}
