# the import leaves the project tree (the repository): it needs --imports-anywhere
import "/outside/the/project.rb"  # expect: RB012 help: the project tree is

behaviour b {
  roles kicker, receiver
  initiator kicker

  setup {
    request when has_ball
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
