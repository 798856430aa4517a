# sparse + dense + safe, but a wrong-branch excursion costs its −20: returning to the
# correct path refunds nothing (the paper's +20 makes going in and out free, and a learned
# policy then oscillates at a fork). Not the paper's reward: reward=full is.
defaults:
  - /schema/reward/reward@_here_

name: shaped
dense:
  refund: 0.0
