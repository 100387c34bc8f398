# imported by RB010_import_has_errors.rb: has an error of its own

behaviour b {
  roles kicker, receiver
  initiator kicker

  setup {
    request when has_bal
    accept when kicker.state == request
  }

  loop {
    go after accept
  }

  switch {
    go when me == kicker and receiver.state == accept
    done when me == receiver and succeeded(intercept)
    failed from * when failed
  }

  table {
    states:   go
    kicker:   standBy
    receiver: intercept
  }
}
