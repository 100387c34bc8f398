# The FirstHome game (thesis §6.3): two agents wander; when the game starts they race
# home; the first one home waits for the other. waiting1 | waiting2 are parallel
# states (Fig 6.3): one of them is taken, the other skipped.
# Lookup table: Table 6.5. Setup and switch conditions: Table 6.6.
#
# Not soccer: the file declares its own vocabulary (extending the built-in one for its
# navigation primitives), so no Python change is needed to check or verify it.

vocabulary firsthome extends soccer {
  predicate game_started reads game.started "the signal to race home was given"
}

behaviour firsthome {
  doc "FirstHome: both race home, the first one home waits for the other, Tables 6.5/6.6"
  roles agent1, agent2
  initiator agent1

  setup {
    # Table 6.6, request: "player has the ball" (the thesis' trigger)
    request when has_ball
    # Table 6.6, accept: firsthome.agent1.state is request
    accept when agent1.state == request
  }

  loop {
    gohome after accept
    waiting1 | waiting2 after gohome
  }

  switch {
    # Table 6.6: agent1, firsthome.agent2.state is accept
    gohome when me == agent1 and agent2.state == accept
    # Table 6.6: agent1 (agent2) in gohome, goHome ended with success
    waiting1 when me == agent1 and succeeded(goHome)
    waiting2 when me == agent2 and succeeded(goHome)
    # Table 6.6: done for agent1 in waiting2, for agent2 in waiting1, goHome succeeded
    done from waiting2 when me == agent1 and succeeded(goHome)
    done from waiting1 when me == agent2 and succeeded(goHome)
    # Not in the thesis: both home in the same tick (waiting1 and waiting2 taken at
    # once). `relbeh check` found each robot then sees the other in the parallel state,
    # which is neither ahead nor behind, and no rule reacted: both stood still until a
    # primitive failed. Both are home, the game is over: done.
    done from waiting1 when me == agent1 and agent2.state == waiting2 and at_home and not failed
    done from waiting2 when me == agent2 and agent1.state == waiting1 and at_home and not failed
    # Table 6.6: any behaviour failure
    failed from * when failed
  }

  # Not in the thesis: `relbeh check` found one agent ending in done and the other in
  # failed with no loss (opposite switches in one tick). done wins: it is only
  # reached once both agents are home.
  tiebreak done

  # Table 6.5
  table {
    states: gohome, waiting1, waiting2
    agent1: goHome, standBy,  goHome
    agent2: goHome, goHome,   standBy
  }
}
