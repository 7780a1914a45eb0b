"""Built weights with known sums, for the partition and joint-partition tests: the
interface of model.LogWeight as far as the sums use it (M, c, linear, a call on
compositions and `continuous` for the saddle point; `linear` is what a tilt adds)."""

import math

import numpy as np

from tapcell.theory.model import AREA_COEFFICIENTS


class Gaussian:
    """ln w = -sum_i (n_i - centre_i)^2 / (2 s^2) + linear . n.  Untilted, its sum over
    compositions is the Gaussian integral over the four free groups, Z = (2 pi)^2 s^4 /
    sqrt(5), to exp(-2 pi^2 s^2) (Poisson); u = kappa c . n is Gaussian, of mean
    kappa c . centre and variance (kappa s)^2 sum_i (c_i - mean c)^2."""

    def __init__(self, centre, s, c=AREA_COEFFICIENTS):
        self.centre, self.s, self.c = np.asarray(centre, float), s, np.asarray(c, float)
        self.M = int(round(self.centre.sum()))
        self.linear = np.zeros(5)

    def ln_z(self):
        """The Gaussian integral: the free groups' precision (I + 1 1^T) / s^2 has
        determinant 5 / s^8, so ln Z = 2 ln(2 pi) + 4 ln s - ln(5) / 2."""
        return 2 * math.log(2 * math.pi) + 4 * math.log(self.s) - 0.5 * math.log(5.0)

    def u_moments(self, kappa):
        """(mean, standard deviation) of u = kappa c . n, untilted."""
        spread = self.c - self.c.mean()
        return (float(kappa * self.c @ self.centre),
                kappa * self.s * math.sqrt(float((spread ** 2).sum())))

    def __call__(self, n):
        n = np.atleast_2d(n)
        return -0.5 * (((n - self.centre) / self.s) ** 2).sum(axis=1) + n @ self.linear

    def continuous(self, n):
        d = np.asarray(n, float) - self.centre
        return (float(-0.5 * ((d / self.s) ** 2).sum() + n @ self.linear),
                -d / self.s ** 2 + self.linear, -np.eye(5) / self.s ** 2)


class Flat:
    """ln w = 0 of M grains with the paper's c_i, untilted (linear is not read): no
    curvature, so no Gaussian peak and no Gaussian width in u anywhere; Z is the number
    of compositions."""

    def __init__(self, M, c=AREA_COEFFICIENTS):
        self.M, self.c, self.linear = M, np.asarray(c, float), np.zeros(5)

    def __call__(self, n):
        return np.zeros(len(np.atleast_2d(n)))

    def continuous(self, n):
        return 0.0, np.zeros(5), np.zeros((5, 5))
