// Found by the units issue: a unit whose powers leave the range of the exponents panicked on an
// overflow; it is an unknown unit now (W0117), kept as written.
class A { pole a: (m^100)^2; pole b: m^120*m^120; var c: m = 2 [(s^100)^2] * b; a = b; }
scheme S { x: A; static { record x.a in (m^100)^2; } }
