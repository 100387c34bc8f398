# Seeded bug: arriving and resting without a priority. A robot tired in the tick the
# load reaches the goal has two rules to different targets holding: a conflict
# (completeness, RB601). A variant of the shipped carry without 'priority 1'.

import "../../../behaviours/carry.rb"
use carry

behaviour carry_no_priority extends carry {
  switch {
    lowering when load_at_goal
  }
}
