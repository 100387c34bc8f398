# a role set of varying size cannot be bound in a nested cell (an absent member would
# leave the inner's member unfilled)
behaviour b {
  roles kicker, receivers[1..2]
  initiator kicker

  setup {
    request when has_ball
    accept when kicker.state == request
  }

  loop {
    go after accept
  }

  switch {
    go when me == kicker
    done when succeeded(fan)
    failed from * when failed
  }

  table {
    states:    go
    kicker:    commit fan(leader = kicker, runners = receivers)  # expect: RB138
    receivers: commit fan(leader = kicker, runners = receivers)
  }
}

behaviour fan {
  roles leader, runners[1..2]
  initiator leader

  setup {
    request when has_ball
    accept when leader.state == request
  }

  loop {
    go after accept
  }

  switch {
    go when me == leader
    done when succeeded(intercept)
    failed from * when failed
  }

  table {
    states:  go
    leader:  standBy
    runners: intercept
  }
}
