// error[E0123]: 4:17
class T { param k = 1; pole p: Pa; p = k; }
scheme S {
    t: T(k = 2, k = 3);
}
