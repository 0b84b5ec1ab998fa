// error[E0102]: 3:5
package p;
use nowhere.*;
class A { pole x: Pa; }
