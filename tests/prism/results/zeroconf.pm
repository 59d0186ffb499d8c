// Zeroconf address configuration (abstracted): a host picks an IP address,
// which is already in use with probability q; it sends N probes, each of
// which (or its answer) is lost with probability loss.  If an answer comes
// back it starts over; after N unanswered probes it uses the address.
// This copy of casestudies/zeroconf.prism leaves N and loss open (give them
// with --const N=...,loss=...).
dtmc

const int N;
const double q = 0.3;
const double loss;

module host
  s : [0..4];        // 0 choose, 1 probing, 2 answered, 3 address in use (ok), 4 collision
  probes : [0..N];
  used : bool;
  tries : [0..3];

  [] s=0 -> q : (s'=1) & (used'=true) & (probes'=0) + 1-q : (s'=1) & (used'=false) & (probes'=0);
  [] s=1 & probes<N & used -> loss : (probes'=probes+1) + 1-loss : (s'=2);
  [] s=1 & probes<N & !used -> (probes'=probes+1);
  [] s=1 & probes=N -> (s'= used ? 4 : 3);
  [] s=2 -> (s'=0) & (probes'=0) & (used'=false) & (tries'=min(tries+1, 3));
  [] s>=3 -> true;
endmodule

label "ok" = s=3;
label "error" = s=4;

rewards "probes"
  [] s=1 & probes<N : 1;
endrewards
