# The organisational layer for soccer (thesis §3.2, after Drogoul and Collinot): how a
# robot chooses its player role, which in turn enables commitments (a pass is only
# requested by a defender) and selects its individual policy (soccer_policies.rb).
# The first rule that holds decides; a robot for which none holds keeps the player
# role its scenario gives it. Add this file to a scenario's behaviours to use it.

organisation {
  goalkeeper when near(own_goal, 1m)
  defender when on_own_half
  attacker
}
