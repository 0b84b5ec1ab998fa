// The transmission's drive chain without its feeding and flushing circuit (the reference's
// plausibility sketch, §4.3): the low-pressure side held at 1.16 MPa, ideal lines, the load
// swept from 0 to 1200 N m at 1000, 1500 and 2000 rpm. The pump cylinder's preload is 1.3 mm (the
// reference's 1.57 mm was for a smaller swash friction), the motor's -7.3 mm (§4.3).
use hydraulics.basic.*;
use transmission.drive.*;

class Constant {
    param value = 0;
    pole out;
    out = value;
}

scheme DriveChain {
    md: Engine(n = 1500);
    pv: Pump(V1 = 56e-6);
    mh: Motor(V1 = 54.8e-6);
    spp: PumpControl(y0 = 1.3e-3);
    spm: MotorControl(y0 = -7.3e-3);
    fp: SwashFriction;
    fm: SwashFriction;
    trr: Reducer;
    acr: Actuator;
    ec: Efficiency;
    low: PressureSource(p0 = 1.16e6);
    nofeed: Constant(value = 0);
    connect md.om = pv.om;
    connect md.M = pv.M1;
    connect pv.M2 = nofeed.out;
    connect pv.p1 = mh.p1 = spp.p1 = spm.p1 = fp.p1 = fm.p1;
    connect pv.p2 = mh.p2 = spp.p2 = spm.p2 = low.p;
    connect pv.Q1 = mh.Q1;
    connect spp.alpha = pv.alpha;
    connect spm.alpha = mh.alpha;
    connect spp.Fsp = fp.Fsp;
    connect spm.Fsp = fm.Fsp;
    connect mh.om = trr.om1;
    connect mh.M = trr.M1;
    connect trr.om2 = acr.om1;
    connect trr.M2 = acr.M1;
    connect acr.Pac = ec.Pac;
    connect pv.Ppv = ec.Ppv;
    connect md.Pmd = ec.Pmd;
    static {
        sweep acr.M2 from 0 to 1200 points 121;
        sweep md.n over [1000, 1500, 2000];
        record acr.om2, pv.p1, pv.alpha, mh.alpha, spp.y, spm.y, md.Md, md.om, pv.Q1, ec.eHS, ec.eG;
    }
}
