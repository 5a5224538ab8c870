# A feasible synthesis problem that `bvverify synth` reports unsat (with an empty core).
# RLS and RLA give the bearing sensor bR identical input, so X cannot tell them apart; Y
# tells them apart through the range sensor alone.  A circuit within the template:
#   X: threshold 3, bR -> X excitatory 1 delay 0          (never spikes; final 1 in both)
#   Y: threshold 3, rng -> Y excitatory 1 delay 0, X -> Y excitatory 1 delay 0
# gives RLS: X 1, Y 2 and RLA: X 1, Y 0 (tests/test_synth.py replays it).
vehicle FalseUnsat

stimulus sweep {
  window 3
  sectors R L
  proximity approaching 1 2
  proximity straight    1 1
  proximity distancing  2 1
  intensity max 2
}

behaviour {
  requirement MOVE "The vehicle reacts to the mate."
  scenario RLS { motion right_to_left straight    action (L-,R-) exercises MOVE }
  scenario RLA { motion right_to_left approaching action (L-,R-) exercises MOVE }
}

partitions {
  partition perception realizes MOVE
  partition horizontal within perception realizes MOVE
  partition depth within perception realizes MOVE
}

circuit {
  sensor bR bearing R
  sensor rng range
  neuron X in horizontal
  neuron Y in depth
  output X, Y
}

actuation exclusive {
  case (L-,R-) when X or Y traces MOVE
  otherwise (L+,R+) traces MOVE
}

table T {
  columns X Y
  row RLS: 1 2
  row RLA: 1 0
}

synth {
  thresholds 1..3
  weights 1..2
  delays 0..1
  allow bearing -> horizontal
  allow range -> depth
  allow horizontal -> depth
  output "models/false_unsat/circuit.bvm"
}
