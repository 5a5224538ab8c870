# A recurrent excitatory loop with delay 1 (tests/test_bounds.py): once neuron 1 spikes, its own
# spike comes back one step later with weight 4 against a threshold of 3, so it spikes at every
# later step whatever the input, its potential climbs by at least 1 a step, and it drives 2 and 3
# at every step.  The limits are those of tests/specs/bounds/calm.spec (the same circuit with the
# loop inhibitory), where they hold.  Here spikes-per-step and potential are violated within one
# window (rate <= 4 holds there: a window has 4 steps); over two windows never reset
# (`check --activity 2`) all three are.
vehicle Seizure

import "models/stimulus/crossing.bvm"

circuit {
  sensor bC bearing C
  neuron 1 threshold 3
  neuron 2 threshold 1
  neuron 3 threshold 1
  synapse bC -> 1 excitatory weight 1 delay 0
  synapse 1 -> 1 excitatory weight 4 delay 1    # the recurrent loop
  synapse 1 -> 2 excitatory weight 1 delay 0
  synapse 2 -> 3 excitatory weight 1 delay 1
  output 3
}

actuation exclusive {
  case (L-,R-) when 3
  otherwise (L+,R+)
}

bounds {
  spikes-per-step <= 2
  rate <= 4
  potential <= 6
}
