# The built-in soccer vocabulary: every name a soccer behaviour may use without
# declaring it. It is written in the .rb language itself, so a non-soccer file can
# declare its own vocabulary the same way (see behaviours/firsthome.rb) and need no
# Python change. Blackboard keys (after `reads`) are written by the field's sensing
# every tick (runtime/field); heuristics and native predicates are computed by the
# runtime (runtime/heuristics.py).

vocabulary soccer {
  player_roles defender, attacker, goalkeeper

  symbol own_goal = point(-4.5, 0)
  symbol opponent_goal = point(4.5, 0)
  symbol field_centre = point(0, 0)

  predicate has_ball reads ball.controlled exclusive "the robot controls the ball between its springs"
  predicate ball_visible reads ball.visible "the ball was seen within the last vision frames"
  predicate ball_kicked reads ball.kicked "this robot kicked the ball within the last second"
  predicate on_own_half reads self.on_own_half "the robot believes it is on its own half"
  predicate ball_moving reads ball.moving "the estimated ball speed exceeds 0.2 m/s"
  predicate closest_to_ball reads team.closest_to_ball "no team mate is nearer to the ball"
  predicate at_home reads self.at_home "the robot is within 0.2 m of its home position"
  predicate near(target: point, within: length) "the robot is within a distance of a point"

  quantity ball_distance: length reads ball.distance "distance to the observed ball"
  quantity ball_speed: speed reads ball.speed "estimated ball speed"
  quantity ball_position: point reads ball.position "observed ball position"
  quantity position: point reads self.position "believed own position"
  quantity heading: angle reads self.heading "believed own heading"
  quantity home: point reads self.home "the robot's home position"

  heuristic pass_target: point "receiver position moved 0.5 m towards the kicker-goal line (7.4)"
  heuristic pass_partner: robot "the team mate closest to the opponent goal (7.4)"
  heuristic receive_position: point "the nearer of (1.2, 3) and (-1.2, 3) on the receiver's side (7.4)"
  # Not in the thesis (issue 16): software for the thesis' hardware
  heuristic pass_target_direct: point "the receiver's believed position itself (for receive)"

  primitive standBy passive "stay, rotate to face the ball"
  primitive goTo(target: point) "navigate to a point (potential fields)"
  primitive goHome "navigate to the home position"
  primitive wander "drive around at random"
  primitive getClose2Ball "drive to the observed ball, arriving slowly"
  primitive intercept "drive to the predicted interception point (7.3, eq. 7.5)"
  primitive aimAndPass(target: point) "turn with the ball towards a target, kick when aligned (7.2)"
  primitive dribble(target: point) "move with the ball towards a point"
  # Not in the thesis (issue 16): software for the thesis' hardware
  primitive softPass(target: point) "aimAndPass, then kick from a reversing base so the ball arrives slowly"
  primitive receive "active reception: onto the ball's path, closing speed under the springs' limit, settle"
}
