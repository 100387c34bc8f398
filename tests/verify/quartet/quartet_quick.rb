# quartet.rb with short timers: a four-robot model small enough for a SPIN cross-check
# in seconds (tests/verify/test_v_spin.py: acceptors hear their fellows in every order).
import "quartet.rb"

behaviour quartet_quick extends quartet {
  params {
    contact.repeat = 0.2s
    contact.timeout = 0.6s
    repeat.max = 1
    request.timeout = 0.6s
  }
}
