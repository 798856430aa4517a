# @package _global_
# The settings the experiment itself names (Table I for DSAC-AE): nothing scaled.
budget_note: ""
