// error[E0129]: 5:21
class T { pole p: Pa; p = 1; }
scheme S {
    t: T[3];
    static { record t.p; }
}
