#pragma once
// Tail probabilities of the F and Student t distributions, for the p-values of the gauge
// studies. Thin wrappers around Boost.Math (boost/math/distributions, package libboost-dev),
// which computes them from the regularised incomplete beta function; kept out of the public
// headers so that only this file's source includes Boost.
namespace rivet::core {

// P(F >= f) for F ~ F(df1, df2): the p-value of an ANOVA F test. f = +inf gives 0 (an effect
// against an error term of exactly zero); df1, df2 >= 1 and f >= 0 (NaN otherwise).
double FUpperTailProbability(double f, int df1, int df2);

// P(|T| >= |t|) for T ~ t(df): the p-value of a two-sided t test; df >= 1 (NaN otherwise).
double StudentTTwoSidedProbability(double t, int df);

// The p quantile of the chi-square distribution with df degrees of freedom (df > 0, 0 < p < 1;
// NaN otherwise): the bounds of the confidence interval of a standard deviation, hence of Cp, Pp.
double ChiSquareQuantile(double p, double df);

// The p quantile of the F distribution with df1, df2 degrees of freedom (df1, df2 > 0, 0 < p < 1;
// NaN otherwise); df2 = +infinity gives that of chi-square(df1) / df1, as the MLS intervals of
// the gauge study use it.
double FQuantile(double p, double df1, double df2);

// The p quantile of Student's t with df degrees of freedom (df > 0, 0 < p < 1; NaN otherwise).
double StudentTQuantile(double p, double df);

// The standard normal distribution: P(Z <= z), and the p quantile (0 < p < 1; NaN otherwise).
double StandardNormalCdf(double z);
double StandardNormalQuantile(double p);

}  // namespace rivet::core
