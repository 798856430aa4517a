"""n-step returns: the TD target looks n rewards ahead before it bootstraps.

For a transition at t, with k ≤ n the number of steps until the episode ends, the batch
ends, or n is reached:

    G_t = Σ_{i<k} γ^i r_{t+i},   y_t = G_t + γ^k (1 − d_{t+k−1}) V(o_{t+k})

where d is *terminated* (a time-limit truncation still bootstraps). With n = 1 this is the
paper's one-step target (Eq. 1). A transition near the end of a collector batch gets the
steps the batch holds (k < n): still a correct k-step target, and it needs no state kept
across batches (a batch is one worker's contiguous steps).
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase


def n_step_targets(td: TensorDictBase, n: int, gamma: float) -> TensorDictBase:
    """Rewrite a time-ordered 1-D batch of transitions in place into n-step transitions.

    Sets ``("next", "reward")`` to G_t, ``("next", "observation")`` to o_{t+k},
    ``("next", "terminated")`` to d_{t+k−1} and adds ``("next", "discount")`` = γ^k, which
    the losses use in place of γ. ``("next", "done")`` marks where an episode ended.
    """
    if n < 1:
        raise ValueError(f"algo.n_step must be at least 1, got {n}")
    steps = td.shape[0]
    reward = td["next", "reward"].reshape(steps).float()
    done = td["next", "done"].reshape(steps).bool()
    terminated = td["next", "terminated"].reshape(steps).bool()
    next_obs = td["next", "observation"]
    # for each t: the last index t+k−1 it may sum up to (an episode end stops it)
    g = torch.zeros(steps)
    last = torch.arange(steps)
    open_ = torch.ones(steps, dtype=torch.bool)  # still summing (no episode end yet)
    for i in range(n):
        idx = torch.arange(steps) + i
        valid = open_ & (idx < steps)
        idx_c = idx.clamp(max=steps - 1)
        g = g + torch.where(valid, gamma**i * reward[idx_c], torch.zeros(()))
        last = torch.where(valid, idx_c, last)
        open_ = valid & ~done[idx_c]
    k = (last - torch.arange(steps) + 1).float()
    shape = td["next", "reward"].shape
    td["next", "reward"] = g.reshape(shape).to(td["next", "reward"].dtype)
    td["next", "observation"] = next_obs[last]
    td["next", "terminated"] = terminated[last].reshape(td["next", "terminated"].shape)
    td["next", "discount"] = (gamma**k).reshape(shape)
    return td
