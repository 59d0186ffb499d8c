// The gambler of models/gambler.prism with the goal N and the winning
// probability p left open (give them with --const N=...,p=...).  She starts
// with half the goal.  The seed is declared but used nowhere, so it may stay
// undefined.
mdp

const int N;
const double p;
const int start = floor(N / 2);
const int seed;

module gambler
  money : [0..N] init start;

  [bet1] money>0 & money<N -> p : (money'=money+1) + 1-p : (money'=money-1);
  [bet2] money>1 & money<N-1 -> p : (money'=money+2) + 1-p : (money'=money-2);
  [stop] money=0 | money=N -> true;
endmodule

label "goal" = money=N;
label "broke" = money=0;
