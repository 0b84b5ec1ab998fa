// error[E0116]: 3:27
class T { pole p: Pa; p = 1; }
class Line { pole n; t: T[n]; }
scheme S { l: Line; }
