// error[E0135]: 4:18
class T { param rho: kg/m3 = 870; pole p: Pa; p = rho; }
scheme S {
    shared param rh0: kg/m3 = 850;
    t: T;
}
