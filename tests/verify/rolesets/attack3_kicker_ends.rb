# attack3 in which only the kicker ends the attack on 'any receivers.succeeded(receive)':
# a receiver's latch is then seen by its partners while it stays in intercept, so the
# 'any' barrier's partner part (one member's latch) decides the kicker's reaction. The
# SPIN cross-check of the 'any' export runs on it (tests/verify/test_v_spin.py).
import "../../../behaviours/attack3.rb"
use attack

behaviour attack3_kicker_ends extends attack3 {
  switch {
    done from intercept priority 1 when me == kicker and any receivers.succeeded(receive)
  }
}
