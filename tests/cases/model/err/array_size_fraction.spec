// error[E0129]: 5:10
class T { pole p: Pa; p = 1; }
scheme S {
    param n = 2.5;
    t: T[n];
}
