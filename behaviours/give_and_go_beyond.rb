# The give-and-go of give_and_go.rb with both passes run by the pass of pass_beyond.rb
# (issue 16's software on the thesis' hardware: softPass towards pass_target_direct,
# active reception). Only the inner commitment differs: the nested cells name `pass`,
# and this file's `pass` is pass_beyond.rb's.

import "give_and_go.rb"
import "pass_beyond.rb"

behaviour give_and_go_beyond extends give_and_go {
  doc "One-two whose two passes are pass_beyond.rb's pass"
}
