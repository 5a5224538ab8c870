# Opportunist, repaired: the smallest change to the published design (spec/opportunist.spec)
# for which every obligation over the circuit and the logic is proved (table, action,
# perception, situation, determinism, realizability, coverage), and for which the claims over every
# input window hold (intent, exhaustive).  Same behaviour, same six scenarios, same intended actions,
# the same closed-loop contracts with the same assumptions; each change is a `note repair_*` below
# that says what changed and why.
#
# Its closed loop does NOT follow a retreating mate: behaviour/follow-slower is violated on
# Fig. 6 (note closed_loop).  No design of the paper's family can meet the three contracts
# together (tests/test_closed_loop_limits.py); this spec does not pretend otherwise: it declares that
# violation an expected finding with its reason (`expect violated`), which check and fuzz must still
# find, and likewise the blind reversal fuzzing finds (note blind_reversal).  Its claims over
# every window hold because it turns only on a clean sweep and backs off on every other window it
# sees (note repair_caution): cautious, by construction, and far from a follower.
#   Macktoobian & KhatamiNejad, "On the Formal Development of Behavioral Reactive Agents:
#   A Systematic Braitenberg-Vehicle Approach", Sections III-IV, Table 1, equation (1).
# Check it with:  bvverify check spec/opportunist_repaired.spec

vehicle OpportunistRepaired

note repair_outputs "Published: Table 1 gives RLD and LRD the same outputs A-D = 1,0,0,1, yet
  they need opposite turns ((L-,R+) and (L+,R-)); no wheel logic can tell them apart
  (realizability).  Neurons 1-7 already differ between the two (neuron 3 fires in LRD), so
  only the output layer changes: LRD now gives A-D = 1,0,1,0, the state LRS gives, which the
  logic already turns (L+,R-).  Cells changed: LRD/C 0 -> 1, LRD/D 1 -> 0.  The synapses into
  A-D are re-synthesized for the new cells (models/opportunist_repaired/circuit.bvm)."
note repair_logic "Published: the guards of (L-,R+) and (L+,R-) both hold on A-D = 1,0,0,1
  (determinism), the state RLD produces.  The (L+,R-) guard drops its D: A and not B and
  (C xor D) becomes A and not B and C.  The two turn guards are now mutually exclusive for
  every output state, not only for the reachable ones, and every scenario keeps its action."
note repair_default "Published: otherwise (L+,R+).  A window in which the mate is never in view
  leaves every output of every circuit false (tests/test_closed_loop_limits.py), so equation (1)
  drives a vehicle that sees nothing forward at full speed, whatever the circuit.  The default is now (L-,R-), the backing-off action: seeing nothing, the vehicle
  backs away.  The case (L-,R-) when A and B and C becomes that default (A and B and C satisfies
  neither turn guard, so RLA and LRA still back off), and (L+,R+) is no longer an action of the
  design: no scenario or situation asks for it.  The price is note closed_loop: a vehicle that
  backs off whenever it is unsure never chases."
note repair_frontal "Found by simulating Fig. 5 (models/mates/suspicious.mate): the mate comes
  straight at the vehicle, so through each control window it stays in the centre sector C, a
  motion that is none of Table 1's six classes (they all sweep R, C, L).  The circuit answered
  many of those windows with the turn (L-,R+), and the vehicle, driving forward by default
  whenever it lost sight of the mate, did not escape faster than the mate approached
  (contract escape-faster).
  RETREAT asks for backing off from any aggressive motion toward the vehicle, and within one
  window a slow head-on approach cannot be told from a mate standing in the way, so the
  situation `frontal` below demands (L-,R-) for every window with the mate in C at every step,
  at any distance (81 windows), and the synth block says `require situations`."
note closed_loop "The contracts below (escape-faster, follow-slower, no-collision) are the paper's
  two speed claims and 'never touches its mate' in assume-guarantee form, judged by geometry on the
  simulated motions.  This design backs off from Fig. 5's approach and keeps clear on all three
  figure motions, but it never chases: on Fig. 6 it reverses on every tick (follow-toward and
  in-view fail).  That is not a gap this spec can close by re-synthesis: every design of the paper's
  family decides from one window, and a slow approach and a slow retreat straight ahead begin with the
  same constant window (C2 C2 C2 C2, or C1 C1 C1 C1 for Fig. 5).  Escaping the approach forces
  (L-,R-) on it, and then no design follows the retreat -- with the four actions, or with a fifth that
  keeps the wheel speeds.  tests/test_closed_loop_limits.py proves this by exhaustive search over
  every window -> action map, and shows that reading the window across ticks (body key
  window_steps = ticks) makes the three motions satisfiable together.  What a design needs instead is
  measured by benchmarks/reference_follower.py (benchmarks/results/reference_follower.md): controllers
  that know the mate's true position and velocity, on this body, with the four actions and one tick of
  latency.  A per-tick law (follow at the speed level just below the mate's) still fails follow-slower on
  35 of 139 fuzzed retreats; one that keeps a running budget of the episode's following speed against the
  mate's fails 1 of 134; a receding-horizon law fails none of 450 (3-5 of 900 on other seeds).  So the
  body suffices: what the paper's family lacks is perception of the mate's own radial velocity (0.5-1 m
  proximity bins show an approach or a retreat only when the mate crosses one) and a memory of the
  episode (alternating speed levels to average below the mate's speed).  benchmarks/radial_designs.py
  measures the first half of that with a finite design: given each tick whether the mate in view moves
  toward or away, and its own wheel speeds, a map found by local search fails escape-faster on 8 of 395
  fuzzed approaches (the paper's perception: 181 of 380) and follow-slower on 86 of 376 retreats (the
  hand-written start rule's failures all lose a fast mate from view); matching the mate's speed from
  below needs the reading's magnitude too.  Both are extensions of the stimulus model, not of this spec: the open next step."
note blind_reversal "Found by bvverify fuzz (--examples 300, seeds 1, 2 and 3: examples 56, 62 and 5): a mate
  standing still behind the vehicle, or coming up behind it and stopping, is out of view (the field of view
  is the 90 degrees ahead), and seeing nothing the vehicle backs off (note repair_default), so it reverses
  into the mate: closest 0.198-0.199 m, inside no-collision's 0.2 m.  check's three figure motions never put
  the mate behind the vehicle (no-collision holds on all three), so the contract declares it
  `expect violated on fuzz`: fuzz judges it, check keeps its own verdict.  It is not one of the proven
  limits, but no small honest fix was found.  Within the paper's family the empty window gets one action,
  and backing off is what the intent staying asks for it ('or is never in view').  The two other answers
  were tried on a copy of this spec: driving forward when blind (case (L-,R-) when E, otherwise (L+,R+))
  clears the fuzzed reversals (300 of 300 pass, seeds 1-3) but breaks intent/staying and fails
  escape-faster on fuzzed approaches (seeds 1-3, examples 38, 91, 5: the mate lost from view is driven at);
  turning in place when blind breaks intent/staying and fails both escape-faster and no-collision under
  fuzzing.  What would fix it is beyond the family: a rear sensor, or a memory of where the mate was."
note window_claims "The same exhaustive claim and approach intent as spec/opportunist.spec, checked over
  every input window, and three more intents, so that no window with the mate in view is unclassified:
  a mate that stays in one sector, one that reverses its sweep, and proximity that both rises and falls
  make the vehicle back off (CAUTIOUS: the vehicle is conservative; none of these is one of Table 1's
  motions, and from one window none can be told from an approach).  The circuit synthesized to Table 1,
  the perception tracks and the frontal situation met none of them: 6904 of the 9999 windows with the mate
  in view were unclassified (the published spec: 6973), and it turned on 1523 windows the intents say back
  off on (_ R1 _ R2 selected (L-,R+)).  bvverify synth with `require intent` did not converge on it
  (13 rounds, 351 windows, 23 minutes, still about 800 failing windows: benchmarks/results/window_claims.md),
  so the caution module below was designed instead (note repair_caution)."
note repair_caution "Published: nothing stops a turn on a window that is not a crossing.  The repair adds a
  caution module (partition caution, neurons PR..T2 and the output E; models/opportunist_repaired/caution.bvm,
  designed by hand and derived there step by step) and `and not E` to both turn guards.  E is true on every
  window with the mate in view except a clean sweep: R, C, L (or L, C, R) at steps 1-3 with proximity never
  rising, then out of view -- the clearly classified straight and distancing tracks are such sweeps.  So the
  vehicle turns on 13 of the 10,000 windows (15 on the circuit kept before issue 30) and backs off on every other window it sees; Table 1's rows, the
  perception tracks and the speeds 1 .. 4/3 keep their actions, and every intent holds.  The module reads
  only the sensors and feeds only E, so the synth block excludes it: the rest is synthesized as before
  (models/opportunist_repaired/circuit.bvm; its header says what was excluded; since issue 30 the canonical
  optimum of each layer), and check verifies the whole.  The price:
  a late, dwelling or partial crossing -- of its class in the general meaning, but no clean sweep -- makes the
  vehicle back off, not turn; no obligation asks for more, and the closed loop still never follows."
note robust_range "The published spec claims its classes at mate speeds 1/3 .. 2 sectors per step and
  fails all six.  This design meets every speed from 1 up to 3/2, not included (robust/* there: a slower mate that
  dwells in a sector, or one at 3/2 or faster, is answered with the wrong action by some class), and 1 .. 4/3 is the range it
  declares; bvverify check --robustness prints the table class x speed."
note repair_sigma "Published: the printed cumulative potential of RLA (6) and LRA (6) is not the
  sum of their printed cells (12 and 10).  The repaired table states the sums; no other cell of
  a neuron 1-7 changes."
note repair_perception "Found by bvverify fuzz (tests/fuzz_regressions/opportunist_repaired-perception-
  seed1.mate): a right-to-left straight crossing at the far level (track R1 C1 L1) gave outputs
  0000 and so (L+,R+), not (L-,R+).  Table 1 fixes one distance per class; PERCEIVE asks for the
  direction independently of depth.  The synth block now says `require perception`: every clearly
  classified window of each class, at every distance it allows (10 tracks), must give the class's
  intended action.  The table cells are unchanged; the circuit is re-synthesized."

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
  `bvverify synth spec/opportunist_repaired.spec` (z3) under the synth template at the end of this
  file, so that the circuit reproduces every neuron cell of Table 1 under the semantics of
  spec/SEMANTICS.md.  They are written to models/opportunist_repaired/circuit.bvm."
note reconstruction "The reconstruction is not unique: layer by layer the fewest synapses, then the least
  weight, leave ties, and the circuit file holds the one z3 reached first.  `bvverify synth
  spec/opportunist_repaired.spec --alternatives 4` lists 8 circuits the minimisation could keep, the
  committed one among them, and every obligation of this spec has the same verdict on all 8; but the
  count is not complete (neurons 4-7 have at least 4 optima, and every search for more optima of A-D
  reached its time limit), so that is evidence, not a proof, that no verdict here depends on the tie."
note stimulus "The stimulus model (models/stimulus/crossing.bvm) is reconstructed too: the
  paper names the scenarios but not the sensor coding.  With binary bearing input and the
  two modules isolated no circuit reproduces Table 1 (bvverify synth proves it unsat);
  intensity-coded bearing plus feed-forward synapses from the horizontal module to the
  depth module does."

import "models/stimulus/crossing.bvm"
import "models/opportunist_repaired/circuit.bvm"
import "models/opportunist_repaired/caution.bvm"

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

  # note repair_frontal: a head-on approach, which none of Table 1's classes describes
  situation frontal "The mate stays in the centre sector through the whole window, at any
    distance: a head-on approach, or a mate standing in the vehicle's way."
    { window C C C C  action (L-,R-)  exercises RETREAT, CAUTIOUS }

  # Section V: "the perceived object's speed will vary, considerably".  The range this design meets,
  # no more (note robust_range): Table 1's sweep up to a third faster.
  robust speeds 1 .. 4/3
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
  # note window_claims: what the vehicle does on the windows that are none of Table 1's motions
  intent staying "A mate that stays in one sector (or is never in view): the vehicle backs off."
    { sweep stays  action (L-,R-)  exercises CAUTIOUS }
  intent reversing "A mate that reverses its sweep across the sectors: the vehicle backs off."
    { sweep reverses  action (L-,R-)  exercises CAUTIOUS }
  intent mixed "The mate's proximity both rises and falls: the vehicle backs off."
    { trend mixed  action (L-,R-)  exercises CAUTIOUS }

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
    # an expected finding (note closed_loop): check and fuzz must still find it violated, or it is stale
    expect violated "No design of the paper's family can meet escape-faster and follow-slower together
      (tests/test_closed_loop_limits.py, exhaustive over every window -> action map): a design decides from
      one window, and a slow approach and a slow retreat straight ahead begin with the same constant window.
      This design chose to escape (note closed_loop)."
  }
  contract no-collision "The vehicle never touches its mate: at every sub-step of every tick the
    two are more than the axle length apart."
  {
    episode run
    guarantee clearance > 0.2
    exercises RETREAT, CAUTIOUS
    # an expected finding only fuzzing shows (note blind_reversal): check's three figure motions never put
    # the mate behind the vehicle, so check keeps its own verdict and bvverify fuzz judges the expectation
    expect violated on fuzz "Seeing nothing, this design backs off (note repair_default, intent staying),
      and it sees only the 90 degrees ahead: bvverify fuzz (--examples 300, seeds 1, 2 and 3) finds it
      reversing blind into a mate standing behind it, within 0.198-0.199 m, inside the 0.2 m clearance.
      Not one of the proven limits; the other answers to the empty window are worse (note blind_reversal)."
  }

  simulate "models/mates/suspicious.mate"
  simulate "models/mates/following.mate"
  simulate "models/mates/wandering.mate"
}

# Phase 2: behaviour partitioning ----------------------------------------------------
partitions {
  partition perception realizes PERCEIVE
  partition horizontal within perception realizes FOLLOW
  partition depth within perception realizes CAUTIOUS, RETREAT
  partition caution within perception realizes CAUTIOUS   # note repair_caution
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
  # note repair_caution: designed by hand (models/opportunist_repaired/caution.bvm)
  neuron PR in caution
  neuron PC in caution
  neuron PL in caution
  neuron U1 in caution
  neuron U2 in caution
  neuron V1 in caution
  neuron V2 in caution
  neuron T in caution
  neuron T2 in caution
  neuron E in caution

  output A, B, C, D, E
  readout >= 1   # an output is true when its final potential is at least 1 (Table 1 read as Boolean)
}

# Phase 4: actuation, equation (1) repaired (notes repair_logic, repair_default, repair_caution) -
actuation exclusive {
  case (L-,R+) when not C and D and (A xor B) and not E  traces FOLLOW
  case (L+,R-) when A and not B and C and not E          traces FOLLOW
  otherwise (L-,R-)                                  traces RETREAT, CAUTIOUS
}

# Table 1: neural dynamics of the vehicle's desired behaviour, as printed -------------
table Table1 "Table 1 of the paper, repaired (notes repair_outputs, repair_sigma)" {
  columns 1 2 3 4 5 6 7 A B C D
  aggregate Σ "cumulative potential: the sum of the row's final potentials" = sum(all)
  #       1 2 3 4 5 6 7   A B C D   Σ
  row RLD: . 1 . 1 . . 1   1 . . 1 | 5
  row RLS: 1 1 . . 1 . 1   . 1 . 1 | 6
  row RLA: 2 1 . . 2 1 1   1 2 1 1 | 12
  row LRD: . 1 1 1 . . 1   1 . 1 . | 6
  row LRS: . . 1 1 . 1 .   1 . 1 . | 5
  row LRA: 1 . 1 1 1 2 .   1 1 2 . | 10
}

# How the circuit was obtained: bvverify synth spec/opportunist_repaired.spec ----------
synth {
  thresholds 1..3
  weights 1..3
  delays 0..2
  allow bearing -> horizontal
  allow range -> depth
  allow horizontal -> depth
  allow horizontal, depth -> outputs
  require perception   # note repair_perception
  require situations   # note repair_frontal
  exclude caution      # note repair_caution: designed by hand, not synthesized
  output "models/opportunist_repaired/circuit.bvm"
}
