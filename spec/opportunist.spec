# Opportunist, as published.
#   Macktoobian & KhatamiNejad, "On the Formal Development of Behavioral Reactive Agents:
#   A Systematic Braitenberg-Vehicle Approach", Sections III-IV, Table 1, equation (1).
# Check it with:  bvverify check spec/opportunist.spec
# This file is the paper as printed.  Nothing here is corrected to make a check pass;
# spec/opportunist_repaired.spec is the separate, repaired design.

vehicle Opportunist

note source "Behaviour from Section III; scenarios and final potentials from Table 1;
  wheel logic from equation (1).  Every number below is the paper's, unless a note says
  it was reconstructed."
note table1 "Table 1 is transcribed cell by cell as printed.  A cell printed blank is
  written '.' and read as a final potential of 0."
note sigma "The paper calls the last column of Table 1 the cumulative potential; this
  spec declares it as the sum of the row's final potentials (aggregate below) and checks
  the printed values against that reading as they are."
note actions "The intended wheel actions are read from the behaviour definition, not from
  the logic: the vehicle turns toward the side the mate moves to when the mate moves
  straight across or away (right-to-left: (L-,R+), left-to-right: (L+,R-)), and any
  approach makes it back off, (L-,R-).  (L+,R+), both wheels faster, is the default."
note logic "Equation (1) is a cases environment ending in 'O. W.' (otherwise).  It gives
  no order, so the cases are read as an unordered set that must be mutually exclusive."
note circuit "Fig. 2 (the circuit) did not survive; only its caption and Table 1 did.  The
  neurons, their partitions and outputs follow the text (neurons 1-3 horizontal, 4-7 depth,
  outputs A-D).  Thresholds, weights and delays were reconstructed by
  `bvverify synth spec/opportunist.spec` (z3) under the synth template at the end of this
  file, so that the circuit reproduces every neuron cell of Table 1 under the semantics of
  spec/SEMANTICS.md.  They are written to models/opportunist/circuit.bvm."
note reconstruction "The reconstruction is not unique: layer by layer the fewest synapses, then the least
  weight, leave ties, and the circuit file holds the one z3 reached first.  `bvverify synth
  spec/opportunist.spec --alternatives 16` counts every circuit the minimisation could keep: 13 (one
  optimum of neurons 1-3, four of 4-7, then 2, 6, 4 or 1 of A-D), the committed one among them, and every
  obligation of this spec has the same verdict on all 13.  So its verdicts are findings about Table 1, the
  logic and the template, not about which of the tied circuits was kept."
note perception "The perception obligations check each scenario's class at every distance it
  allows (a straight crossing at proximity 1, 2 or 3), as the behaviour definition asks.  Table 1
  fixes one distance per class, and the circuit below is a reconstruction minimised to reproduce
  Table 1 alone, so verdicts at the other distances are about that reconstruction, not about the
  lost Fig. 2."
note figures "Figs. 5-7 (suspicious dynamics, following, wandering) did not survive either.
  The mate scripts in models/mates/ reconstruct the motions their captions and Section IV
  describe; the simulation body in models/vehicles/opportunist.vehicle is an assumption."
note stimulus "The stimulus model (models/stimulus/crossing.bvm) is reconstructed too: the
  paper names the scenarios but not the sensor coding.  With binary bearing input and the
  two modules isolated no circuit reproduces Table 1 (bvverify synth proves it unsat);
  intensity-coded bearing plus feed-forward synapses from the horizontal module to the
  depth module does."

import "models/stimulus/crossing.bvm"
import "models/opportunist/circuit.bvm"

# Phase 1: behaviour definition (Section III) ------------------------------------------
behaviour {
  requirement PERCEIVE "The vehicle perceives the mate's proximity motions qualitatively:
    its horizontal direction (left-to-right or right-to-left), independently of whether
    it approaches, moves straight or distances."
  requirement FOLLOW "The vehicle follows a local agent, its mate, by chasing it."
  requirement CAUTIOUS "The vehicle is conservative approaching its mate and never
    approaches it rapidly."
  requirement RETREAT "Any aggressive motion of the mate toward the vehicle leads to the
    vehicle's unconditional backtracking."

  scenario RLD { motion right_to_left distancing  action (L-,R+)  exercises PERCEIVE, FOLLOW, CAUTIOUS }
  scenario RLS { motion right_to_left straight    action (L-,R+)  exercises PERCEIVE, FOLLOW }
  scenario RLA { motion right_to_left approaching action (L-,R-)  exercises PERCEIVE, RETREAT }
  scenario LRD { motion left_to_right distancing  action (L+,R-)  exercises PERCEIVE, FOLLOW, CAUTIOUS }
  scenario LRS { motion left_to_right straight    action (L+,R-)  exercises PERCEIVE, FOLLOW }
  scenario LRA { motion left_to_right approaching action (L-,R-)  exercises PERCEIVE, RETREAT }

  # Section V: "Opportunist may have other behaviors, where the perceived object's speed will vary,
  # considerably."  Each class crossed at any speed from a third of Table 1's sweep (the mate dwells
  # three steps per sector) to twice it (it skips every other sector), spec/SEMANTICS.md, Mate speed.
  robust speeds 1/3 .. 2
  # Every input window, not only Table 1's tracks (spec/SEMANTICS.md, Intent and exhaustiveness).
  # Table 1's note, checked as printed: the six classes -- in their general meaning, a sweep across the
  # sectors with rising, constant or falling proximity -- and the declared intents and situations
  # must cover every window in which the mate is in view.
  exhaustive "Table 1's note: the considered scenarios do cover all types of planar motion of the
    perceived object, exhaustively."
  # RETREAT over the whole input domain: the mate comes nearer at some step and never recedes.
  intent approach "Any aggressive motion of the mate toward the vehicle leads to backing off,
    wherever in the field of view and however late in the window it comes."
    { trend rising  action (L-,R-)  exercises RETREAT }

  # The paper's two speed claims (Section IV) and "never touches its mate", as closed-loop
  # contracts judged on each simulated motion (spec/SEMANTICS.md, Closed-loop contracts).
  # Episodes and assumptions are the mate's own motion (toward or away from the vehicle's start
  # pose), never the scripts' phase tags nor the vehicle's motion; they say when a claim is owed: the same
  # numbers in spec/opportunist.spec and spec/opportunist_repaired.spec.
  contract escape-faster "Whenever the mate approaches, the vehicle escapes faster than the
    mate approaches (|f_obj|' < |s_veh|')."
  {
    episode approach
    assume ticks >= 5              # a sustained approach: at least five control ticks
    assume start-in-view           # the mate in view of the start pose when the approach begins
    assume speed 0.3 .. 0.8        # the mate's own mean speed, times the body's max_speed
    assume settle 1                # judged from the episode's second tick: one tick of latency
    guarantee escape-faster
    exercises RETREAT
  }
  contract follow-slower "As the mate gets away, the vehicle follows it -- toward it, but more
    slowly than it retreats (|f_obj|' > |s_veh|') -- and keeps it in view."
  {
    episode retreat
    assume ticks >= 8
    assume start-in-view
    assume speed 0.3 .. 0.8
    assume settle 2                # judged from the third tick: latency, then one speed step
    guarantee follow-toward        # mean following speed > 0: "met by not following" is a violation
    guarantee follow-slower        # mean following speed < mean retreat speed
    guarantee in-view >= 0.6       # the mate in view on at least 60 % of the episode's ticks
    exercises FOLLOW, CAUTIOUS
  }
  contract no-collision "The vehicle never touches its mate: at every sub-step of every tick the
    two are more than the axle length apart."
  {
    episode run
    guarantee clearance > 0.2
    exercises RETREAT, CAUTIOUS
  }

  # motions of Figs. 5-7 (reconstructed scripts; the figures themselves are lost).
  simulate "models/mates/suspicious.mate"
  simulate "models/mates/following.mate"
  simulate "models/mates/wandering.mate"
}

# Phase 2: behaviour partitioning ----------------------------------------------------
partitions {
  partition perception realizes PERCEIVE
  partition horizontal within perception realizes FOLLOW
  partition depth within perception realizes CAUTIOUS, RETREAT
}

# Phase 3: partition realization (structure; the numbers come from the import above) --
circuit {
  sensor bR bearing R
  sensor bC bearing C
  sensor bL bearing L
  sensor rng range

  neuron 1 in horizontal
  neuron 2 in horizontal
  neuron 3 in horizontal
  neuron 4 in depth
  neuron 5 in depth
  neuron 6 in depth
  neuron 7 in depth
  neuron A in perception
  neuron B in perception
  neuron C in perception
  neuron D in perception

  output A, B, C, D
  readout >= 1   # an output is true when its final potential is at least 1 (Table 1 read as Boolean)
}

# Phase 4: actuation, equation (1) exactly as printed ------------------------------
actuation exclusive {
  case (L-,R-) when A and B and C                    traces RETREAT
  case (L-,R+) when not C and D and (A xor B)        traces FOLLOW
  case (L+,R-) when A and not B and (C xor D)        traces FOLLOW
  otherwise (L+,R+)                                  traces FOLLOW
}

# Table 1: neural dynamics of the vehicle's desired behaviour, as printed -------------
table Table1 "Neural Dynamics of the Vehicle's Desired Behavior" {
  columns 1 2 3 4 5 6 7 A B C D
  aggregate Σ "cumulative potential: the sum of the row's final potentials" = sum(all)
  #       1 2 3 4 5 6 7   A B C D   Σ
  row RLD: . 1 . 1 . . 1   1 . . 1 | 5
  row RLS: 1 1 . . 1 . 1   . 1 . 1 | 6
  row RLA: 2 1 . . 2 1 1   1 2 1 1 | 6
  row LRD: . 1 1 1 . . 1   1 . . 1 | 6
  row LRS: . . 1 1 . 1 .   1 . 1 . | 5
  row LRA: 1 . 1 1 1 2 .   1 1 2 . | 6
}

# How the lost circuit was reconstructed: bvverify synth spec/opportunist.spec --------
synth {
  thresholds 1..3
  weights 1..3
  delays 0..2
  allow bearing -> horizontal
  allow range -> depth
  allow horizontal -> depth
  allow horizontal, depth -> outputs
  output "models/opportunist/circuit.bvm"
}
