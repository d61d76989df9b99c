/*
 * chi2.c: quantiles of the chi-square distribution, for the quality
 * control of the covariance (sba_covariance.h; Triggs et al., section 10).
 *
 * The distribution function of chi^2 with k degrees of freedom is the
 * regularized incomplete gamma function P(k/2, x/2), computed by its
 * power series below a + 1 and by the continued fraction of its
 * complement above (Abramowitz and Stegun 6.5.29 and 6.5.31, the fraction
 * evaluated by the modified Lentz method); the quantile is the root of
 * P(k/2, x/2) = q, bracketed around the Wilson-Hilferty approximation and
 * found by bisection to the last bits.  log Gamma is computed here (the
 * C library's lgamma writes the global signgam: not safe in threads).
 *
 * Copyright (c) 2026 The sba developers.  BSD-2-Clause, see LICENSE.
 */
#include <math.h>

#include "sba_internal.h"
#include "sba_covariance.h"

/* log Gamma(x), x > 0: the recurrence up to x >= 10, then Stirling's
   series (error below 1e-14 there) */
static double log_gamma(double x)
{
  double shift = 0.0, x2;
  while (x < 10.0) {
    shift += log(x);
    x += 1.0;
  }
  x2 = 1.0 / (x * x);
  return (x - 0.5) * log(x) - x + 0.91893853320467274178 +
         (1.0 / 12.0 - x2 * (1.0 / 360.0 - x2 * (1.0 / 1260.0 -
                                                x2 / 1680.0))) /
             x -
         shift;
}

/* P(a, x), a > 0, x >= 0 */
static double gamma_p(double a, double x)
{
  const double lpre = a * log(x) - x - log_gamma(a);
  int n;
  if (x <= 0.0) return 0.0;
  if (x < a + 1.0) { /* sum x^n / ((a+1)..(a+n)) */
    double term = 1.0 / a, sum = term, d = a;
    for (n = 0; n < 100000; ++n) {
      d += 1.0;
      term *= x / d;
      sum += term;
      if (term < sum * 1e-17) break;
    }
    return sum * exp(lpre);
  } else { /* Q(a, x) by its continued fraction */
    const double tiny = 1e-300;
    double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d, an, del;
    for (n = 1; n < 100000; ++n) {
      an = -n * (n - a);
      b += 2.0;
      d = an * d + b;
      if (fabs(d) < tiny) d = tiny;
      c = b + an / c;
      if (fabs(c) < tiny) c = tiny;
      d = 1.0 / d;
      del = d * c;
      h *= del;
      if (fabs(del - 1.0) < 1e-16) break;
    }
    return 1.0 - exp(lpre) * h;
  }
}

/* the standard normal quantile, to about 1e-3 (a starting guess only) */
static double normal_guess(double q)
{
  const double t = sqrt(-2.0 * log(q < 0.5 ? q : 1.0 - q));
  const double z = t - (2.515517 + t * (0.802853 + t * 0.010328)) /
                           (1.0 + t * (1.432788 + t * (0.189269 +
                                                       t * 0.001308)));
  return q < 0.5 ? -z : z;
}

SBA_PUBLIC double sba_chi2_quantile(double q, double dof)
{
  double lo, hi, guess, h;
  int it;
  if (!(q > 0.0 && q < 1.0 && dof > 0.0 && isfinite(dof))) return NAN;
  /* Wilson-Hilferty: (x/k)^(1/3) is nearly normal */
  h = 2.0 / (9.0 * dof);
  guess = 1.0 - h + normal_guess(q) * sqrt(h);
  guess = guess > 0.0 ? dof * guess * guess * guess : 0.5 * dof;
  if (!(guess > 0.0)) guess = 1e-300;
  lo = guess, hi = guess;
  for (it = 0; it < 2000 && gamma_p(0.5 * dof, 0.5 * lo) > q; ++it) lo *= 0.5;
  for (it = 0; it < 2000 && gamma_p(0.5 * dof, 0.5 * hi) < q; ++it) hi *= 2.0;
  for (it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;
    if (gamma_p(0.5 * dof, 0.5 * mid) < q) lo = mid;
    else hi = mid;
  }
  return 0.5 * (lo + hi);
}
