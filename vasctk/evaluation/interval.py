"""How sure a success rate over episodes is: the Wilson score 95 % interval (scipy)."""

from __future__ import annotations

from scipy.stats import binomtest


def wilson(successes: int, episodes: int, level: float = 0.95) -> tuple[float, float]:
    """The Wilson score interval of ``successes`` out of ``episodes`` (as fractions); it
    stays inside [0, 1] and is not empty at 0 or all successes, unlike the normal one."""
    if episodes <= 0:
        return float("nan"), float("nan")
    ci = binomtest(int(successes), int(episodes)).proportion_ci(level, method="wilson")
    return float(ci.low), float(ci.high)


def success_interval(success) -> dict[str, float]:
    """Episodes, successes, the rate and its Wilson interval of a column of outcomes."""
    n, k = len(success), int(sum(bool(s) for s in success))
    low, high = wilson(k, n)
    return {"episodes": n, "successes": k, "mean": k / n if n else float("nan"),
            "mean_low": low, "mean_high": high}  # fmt: skip


def rate_with_interval(successes: int, episodes: int) -> str:
    """``85 % [64, 95]``: the rate and its Wilson 95 % interval, in percent."""
    low, high = wilson(successes, episodes)
    return f"{100 * successes / episodes:.0f} % [{100 * low:.0f}, {100 * high:.0f}]"
