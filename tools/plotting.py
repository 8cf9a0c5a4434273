"""What td3sim's plot tools share: matplotlib without a display, or a clear error without it, and
the interval of a mean over seeds."""
import math
import sys

# Student's t at 0.975 for 1 to 30 degrees of freedom (a two-sided 95% interval); 1.96 beyond.
T_975 = [12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
         2.201, 2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
         2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042]


def mean_ci(values):
    """(mean, low, high): the mean of `values` (one per seed) and its 95% t interval; with one
    value, low = high = mean."""
    m = sum(values) / len(values)
    if len(values) < 2:
        return m, m, m
    df = len(values) - 1
    sd = math.sqrt(sum((v - m) ** 2 for v in values) / df)
    half = (T_975[df - 1] if df <= len(T_975) else 1.96) * sd / math.sqrt(len(values))
    return m, m - half, m + half


def pyplot(tool):
    """matplotlib.pyplot on the Agg backend, or None after one error line naming `tool`."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print(f"{tool}: error: python3-matplotlib is missing (tools/setup.sh --report)",
              file=sys.stderr)
        return None
    return plt
