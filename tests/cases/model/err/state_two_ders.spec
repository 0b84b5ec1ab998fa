// error[E0111]: 5:5
class A {
    state y: m = 0;
    der y = 1;
    der y = 2;
}
