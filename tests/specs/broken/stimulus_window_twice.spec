# expect: 10:10: stimulus 'crossing' gives its window twice
vehicle Mini
stimulus crossing {
  window 4
  sectors R C L
  proximity approaching 1 2 3
  proximity straight    2 2 2
  proximity distancing  3 2 1
  intensity max 3
  window 5
}
behaviour {
  requirement GO "go toward the mate"
  scenario RLD { motion right_to_left distancing action (L-,R+) exercises GO }
}
partitions {
  partition p realizes GO
}
circuit {
  sensor bR bearing R
  neuron A in p threshold 1
  synapse bR -> A excitatory weight 1 delay 0
  output A
}
actuation exclusive {
  case (L-,R+) when A traces GO
  otherwise (L+,R+) traces GO
}
table T {
  columns A
  row RLD: 1
}
