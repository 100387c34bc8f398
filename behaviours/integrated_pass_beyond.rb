# The integrated pass committed until the ball is received
# (behaviours/integrated_pass_received.rb) with the software of behaviours/pass_beyond.rb
# for the thesis' hardware (issue 16). Not in the thesis: the kicker runs
# softPass(pass_target_direct), the receiver receive; the rules that name the
# primitives name these instead. Everything else is the integrated pass.
import "integrated_pass_received.rb"

behaviour integrated_pass_beyond extends integrated_pass_received {
  doc "Integrated pass until received, with softPass and receive (not in the thesis)"

  switch {
    intercept when me == kicker and behaviour == softPass and ball_kicked
    done from intercept when me == receiver and succeeded(receive)
  }

  table {
    states:   preparing,                    intercept
    kicker:   softPass(pass_target_direct), standBy
    receiver: goTo(receive_position),       receive
  }
}
