// error[E0101]: 4:8
class Res { pole p: Pa; }
scheme S {
    r: Rse;
}
