# The simple pass (behaviours/pass.rb, thesis §6.2.1) with software beyond the thesis
# for the thesis' hardware (issue 16): the same commitment, states, setup, switch
# conditions and communication parameters; only Table 6.1's lookup table names other
# primitives and a heuristic, and the two rules that name a primitive name these. Not
# in the thesis:
#   softPass(pass_target_direct)  kick from a reversing base so that the fixed 2.2 m/s
#                                 kick arrives at the receiver at about 0.35 m/s
#   receive                       active reception: onto the ball's path, closing speed
#                                 under the springs' 0.55 m/s, hold 1 s before success
# runtime/field/primitives/softpass.py, reception.py; runtime/field/pass_planning.py.
# Declared as a variant of `pass` that keeps its name: the field trial kinds, the
# scenarios and the policies know the commitment as `pass`.

import "pass.rb"

behaviour pass extends pass {
  doc "Simple pass, kicker to receiver, with softPass and receive (not in the thesis)"

  switch {
    intercept when me == kicker and behaviour == softPass and ball_kicked
    done from intercept when me == receiver and succeeded(receive)
  }

  table {
    states:   preparing,                    intercept
    kicker:   softPass(pass_target_direct), standBy
    receiver: standBy,                      receive
  }
}
