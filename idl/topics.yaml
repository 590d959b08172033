# The topics of one run: the one table. Names are relative to the run's
# namespace (rt/<namespace>/<name> on the wire, /<namespace>/<name> in ROS 2);
# type is the message of idl/msg/<type>.idl (layer: the Responsibility
# message's layer field); qos the QoS profile by name (launch_scripts/qos.yaml);
# from / to the components of a MOSAIC-MR run (the agent components publish
# action and rl/responsibility in place of arbiter; the walker's components
# use the same topics).
#
# Made from this file: the C++ constants mosaic::topics::<id>, <id> being the
# name with '/' as '_' (mosaic/topics.hpp in the build tree, by
# bridge/codegen/mosaic_tables.py), the Python tools' list (mosaic_dds.topics)
# and the README's topic table (`python3 -m mosaic_dds topics`; a test keeps
# the README equal to it).
topics:
  - name: state
    type: State
    qos: lockstep
    from: plant
    to: [reward, forward, rl, arbiter]
    rate: one per control step (plus one per trial end)
    description: x(k), the transition k-1 -> k (x(k-1), u(k-1) [N m], r(k-1)) and the trial's place in the schedule
  - name: reward/estimate
    type: RewardEstimate
    qos: lockstep
    from: reward
    to: [rl]
    rate: one per step
    description: every reward module's estimate r_hat_j (Eq 3) and their mix by lambda_r (Eq 21)
  - name: reward/responsibility
    type: Responsibility
    layer: reward
    qos: lockstep
    from: reward
    to: [arbiter]
    rate: one per step
    description: lambda_r of every reward module (Eq 1), its prior and the next step's
  - name: forward/prediction
    type: ForwardPrediction
    qos: lockstep
    from: forward
    to: [rl]
    rate: one per step
    description: every forward module's prediction (Eq 13), their mix by lambda_f (Eq 22) and d xdot_hat / d u
  - name: forward/responsibility
    type: Responsibility
    layer: forward
    qos: lockstep
    from: forward
    to: [arbiter]
    rate: one per step
    description: lambda_f of every forward module (Eq 11), its prior and the next step's
  - name: rl/candidates
    type: RlCandidates
    qos: lockstep
    from: rl
    to: [arbiter]
    rate: one per step
    description: every RL module's TD error (Eq 20) and action u_k (Eq 28)
  - name: action
    type: Action
    qos: lockstep
    from: arbiter
    to: [plant]
    rate: one per step with an action
    description: u(k), the actions mixed by lambda_c (Eq 29) [N m]
  - name: rl/responsibility
    type: Responsibility
    layer: rl
    qos: lockstep
    from: arbiter
    to: [rl, plant]
    rate: one per step
    description: lambda_c of every RL module (Eq 17) and its prior (Eq 23)
  - name: trial_summary
    type: TrialSummary
    qos: lockstep_log
    from: plant
    to: [recorder]
    rate: one per trial
    description: one finished trial (cumulative reward, steps, mean lambda_c and squared TD error per RL module); a row of trials.csv
  - name: walker_trial
    type: WalkerTrial
    qos: lockstep_log
    from: plant
    to: [recorder]
    rate: one per trial (walker)
    description: one finished walker trial (steps, fall, strides, cumulative reward, summed lambda_c per RL module); a row of the walker's trials.csv
  - name: walker_sample
    type: WalkerSample
    qos: lockstep
    from: plant
    to: [recorder]
    rate: one per control step of a seed's first trial (walker)
    description: x, stance leg, torque [N m], heel strike and lambda_c of one step; a row of the walker's trajectory.csv
