# The individual layer for soccer (thesis Fig 5.1 and the basicbehaviour/3 rules of
# §5.6): per player role, an ordered list of primitives with preconditions. The first
# whose condition holds runs, whenever no commitment selects a primitive.

individual defender {
  dribble(opponent_goal) when has_ball and not on_own_half
  standBy when has_ball
  getClose2Ball when ball_visible and closest_to_ball
  goHome
}

individual attacker {
  dribble(opponent_goal) when has_ball
  getClose2Ball when ball_visible and closest_to_ball
  goTo(receive_position) when ball_visible
  wander
}

individual goalkeeper {
  getClose2Ball when ball_visible and ball_distance < 1m
  goHome
}
