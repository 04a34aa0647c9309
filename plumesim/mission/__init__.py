"""One mission: the scenarios as data (scenarios.py), the policy planner -> guidance -> autopilot
(policy.py), a MuJoCo mission (missions.py) and its log (log.py), the kinematic point vehicle
(kinematic.py) and the Monte Carlo runners with their overrides (runners.py).
"""
