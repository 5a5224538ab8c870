# A two-neuron synthesis problem for tests/test_synth.py: X (horizontal) reads the two
# bearing sensors, Y (depth) reads only X.  The table was computed with the interpreter from
#   X: threshold 2, bL -> X excitatory 2 delay 0, bR -> X inhibitory 1 delay 1
#   Y: threshold 2, X -> Y excitatory 1 delay 1
# so a circuit within the template exists; synthesis may find a different one.
vehicle TinySynth

import "models/tiny/circuit.bvm"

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
  scenario RLA { motion right_to_left approaching action (L-,R-) exercises MOVE }
  scenario RLS { motion right_to_left straight    action (L+,R+) exercises MOVE }
  scenario LRA { motion left_to_right approaching action (L-,R-) exercises MOVE }
  scenario LRD { motion left_to_right distancing  action (L+,R+) exercises MOVE }
}

partitions {
  partition perception realizes MOVE
  partition horizontal within perception realizes MOVE
  partition depth within perception realizes MOVE
}

circuit {
  sensor bR bearing R
  sensor bL bearing L
  neuron X in horizontal
  neuron Y in depth
  output X, Y
}

actuation exclusive {
  case (L-,R-) when Y traces MOVE
  otherwise (L+,R+) traces MOVE
}

table T {
  columns X Y
  row RLA: 1 1
  row RLS: 1 0
  row LRA: 0 1
  row LRD: 0 0
}

synth {
  thresholds 1..3
  weights 1..2
  delays 0..1
  allow bearing -> horizontal
  allow horizontal -> depth
  output "models/tiny/circuit.bvm"
}
