# A three-neuron synthesis problem for `require intent` (tests/test_synth.py): X (horizontal) reads the
# bearing sensors, Y (depth) the range sensor, the output Z reads X and Y; Z makes the vehicle back off.
# The table fixes only Z on the four scenarios; the intent asks Z on every rising window (28 of the
# 125 windows of the domain), which the first circuit synthesized to the table alone does not meet, so
# synthesis needs more than one round of counterexample-guided search.  `require perception` too, so that
# `bvverify check` proves every obligation of the circuit written.
vehicle TinyIntent

import "models/tiny_intent/circuit.bvm"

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
  intent approach "any approach backs off" { trend rising  action (L-,R-)  exercises MOVE }
}

partitions {
  partition perception realizes MOVE
  partition horizontal within perception realizes MOVE
  partition depth within perception realizes MOVE
}

circuit {
  sensor bR bearing R
  sensor bL bearing L
  sensor rng range
  neuron X in horizontal
  neuron Y in depth
  neuron Z in perception
  output Z
}

actuation exclusive {
  case (L-,R-) when Z traces MOVE
  otherwise (L+,R+) traces MOVE
}

table T {
  columns Z
  row RLA: 1
  row RLS: 0
  row LRA: 1
  row LRD: 0
}

synth {
  thresholds 1..3
  weights 1..2
  delays 0..1
  allow bearing -> horizontal
  allow range -> depth
  allow horizontal, depth -> outputs
  require perception
  require intent
  output "models/tiny_intent/circuit.bvm"
}
