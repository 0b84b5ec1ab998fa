// error[E0123]: 5:17
class T { param k = 1; pole p: Pa; p = k; }
scheme S {
    t: T[2];
    t[2](k = 3, k = 4);
}
