// error[E0118]: 3:17
scheme S { }
class A extends S { pole p; }
