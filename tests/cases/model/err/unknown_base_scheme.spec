// error[E0133]: 4:18
class T { pole p: Pa; p = 1; }
scheme A { t: T; }
scheme B extends Aa { }
