// error[E0119]: 3:26
class A { pole p: Pa; b: B; }
class B { pole p: Pa; a: A; }
scheme S { x: A; }
