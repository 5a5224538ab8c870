# The circuit of tests/specs/bounds/seizure.spec with its recurrent loop made inhibitory
# (tests/test_bounds.py).  Neuron 1's threshold is the most it can get from the sensor in one step
# (weight 1 x intensity 3), so its residual stays below 3; its own spike comes back one step later
# with weight -3, so it cannot spike two steps running.  On a run of any length at most two neurons
# spike at one step, no neuron spikes more than every other step and the total potential stays at
# most 6.  The limits below hold over one window (maxima 2, 2 and 6) and are the maxima over two
# windows never reset (`check --activity 2`: 2, 4 and 6).
vehicle Calm

import "models/stimulus/crossing.bvm"

circuit {
  sensor bC bearing C
  neuron 1 threshold 3
  neuron 2 threshold 1
  neuron 3 threshold 1
  synapse bC -> 1 excitatory weight 1 delay 0
  synapse 1 -> 1 inhibitory weight 3 delay 1    # recurrent, delay 1: a refractory step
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
