# attack3 with a set of three receivers (four robots): the size issue 13's performance
# target names. docs/verification.md gives its state counts.
import "../../../behaviours/attack3.rb"

use attack

behaviour attack4 extends attack3 {
  roles kicker, receivers[3]
}
