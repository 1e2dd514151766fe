MODULE MddpgServer
    !
    ! mddpg robot server: protocol "mddpg 1" (docs/robot_protocol.md of the mddpg package).
    !
    ! NOT TESTED ON A CONTROLLER: written against the RAPID reference manuals. Its logic is
    ! kept small and mirrored by mddpg/robot/virtual.py (tested over 127.0.0.1): one client at
    ! a time, a handshake per connection, lines of at most 80 bytes read one byte at a time
    ! (a bad line is dropped up to its LF and answered "ERR 0 FRAME"), a watchdog, per-MOVE
    ! limits, a relative MOVE in the base frame answered after the motion with the new state.
    !
    ! Needs RobotWare 6 with the options Socket Messaging (PC Interface) and Force Control
    ! (FCCalib, FCGetForce). Before use, teach (see docs/robot_protocol.md, "RAPID side"):
    !   tMddpg  the tool: TCP at O' (the peg tops, midway between the pegs), Z along the pegs
    !   wHoles  a work object at the bottom of the holes, Z up: the paper's base frame
    !   lPegs   the load of the gripper and pegs (for the force sensor's compensation)
    !   pHome   the approach pose: pegs coaxial with the holes, tips 0.5 mm above the top faces
    ! and set SERVER_IP to the controller's address on the PC's network.
    !
    ! Every line: "<VERB> <seq> <fields>*HH" + LF, HH = XOR of the bytes before "*" (2 hex).

    CONST string PROTO := "mddpg";
    CONST num VERSION := 1;
    CONST num MAX_LINE := 80;                 ! bytes per line, LF included
    CONST string SERVER_IP := "192.168.125.1";
    CONST num SERVER_PORT := 50007;
    CONST num WATCHDOG := 10;                 ! s without a byte from the PC: stop, drop it
    CONST num MAX_MM := 2;                    ! per MOVE, each axis (mm): >= the step limits
    CONST num MAX_DEG := 0.5;                 ! per MOVE, each axis (deg)
    CONST num FORCE_SIGN := 1;                ! -1 if the sensor gives the force on the tool
    CONST num MM_DEC := 3;                    ! decimals: mm, N (3); deg, Nm (4)
    CONST num DEG_DEC := 4;
    CONST num MM_LIM := 9999.999;             ! saturation of the number formats
    CONST num DEG_LIM := 999.9999;
    CONST string LF := "\0A";

    PERS tooldata tMddpg := [TRUE,[[0,0,200],[1,0,0,0]],[1,[0,0,100],[1,0,0,0],0,0,0]];
    PERS wobjdata wHoles := [FALSE,TRUE,"",[[600,0,200],[1,0,0,0]],[[0,0,0],[1,0,0,0]]];
    PERS loaddata lPegs := [1,[0,0,100],[1,0,0,0],0,0,0];
    CONST robtarget pHome := [[0,0,160.5],[1,0,0,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
    VAR speeddata vStep := [5,5,5000,5000];   ! slow: a step is at most MAX_MM

    VAR socketdev server;
    VAR socketdev client;
    VAR bool said_hello;
    VAR string fields{9};                     ! tokens of the request being handled
    VAR num nfields;

    PROC main()
        FCCalib lPegs;
        SocketCreate server;
        SocketBind server, SERVER_IP, SERVER_PORT;
        SocketListen server;
        WHILE TRUE DO
            SocketAccept server, client \Time:=WAIT_MAX;
            said_hello := FALSE;
            Serve;
            SocketClose client;
        ENDWHILE
    ENDPROC

    ! Read lines one byte at a time until the PC leaves or the watchdog fires.
    PROC Serve()
        VAR string line := "";
        VAR string ch;
        VAR bool dropping := FALSE;
        WHILE TRUE DO
            SocketReceive client \Str:=ch \ReadNoOfBytes:=1 \Time:=WATCHDOG;
            IF ch = LF THEN
                IF dropping THEN
                    SendLine "ERR 0 FRAME line too long";
                ELSE
                    Handle line;
                ENDIF
                line := "";
                dropping := FALSE;
            ELSEIF NOT dropping THEN
                IF StrLen(line) >= MAX_LINE - 1 THEN
                    dropping := TRUE;
                    line := "";
                ELSE
                    line := line + ch;
                ENDIF
            ENDIF
        ENDWHILE
    ERROR
        IF ERRNO = ERR_SOCK_TIMEOUT THEN
            ! the PC went silent: make sure nothing moves, then wait for a new connection
            StopMove;
            ClearPath;
            StartMove;
            RETURN;
        ELSEIF ERRNO = ERR_SOCK_CLOSED THEN
            RETURN;
        ENDIF
        RAISE;
    ENDPROC

    PROC Handle(string line)
        VAR num star;
        VAR string body;
        VAR string verb;
        VAR string seqs;
        VAR num seq;
        star := StrFind(line, 1, "*");
        IF star <> StrLen(line) - 2 OR star < 4 THEN
            SendLine "ERR 0 FRAME no checksum";
            RETURN;
        ENDIF
        body := StrPart(line, 1, star - 1);
        IF StrMap(StrPart(line, star + 1, 2), "abcdef", "ABCDEF") <> Checksum(body) THEN
            SendLine "ERR 0 FRAME checksum";
            RETURN;
        ENDIF
        Split body;
        IF nfields < 2 OR nfields > 8 THEN
            SendLine "ERR 0 FRAME no VERB and seq";
            RETURN;
        ENDIF
        IF NOT StrToVal(fields{2}, seq) THEN
            SendLine "ERR 0 FRAME no VERB and seq";
            RETURN;
        ENDIF
        verb := fields{1};
        seqs := fields{2};
        IF verb = "HELLO" THEN
            IF nfields <> 4 OR fields{3} <> PROTO OR fields{4} <> NumToStr(VERSION, 0) THEN
                Err seqs, "VERSION", "this robot speaks mddpg 1";
                RETURN;
            ENDIF
            said_hello := TRUE;
            SendLine "HELLO " + seqs + " " + PROTO + " " + NumToStr(VERSION, 0) + " rapid "
                + Fmt(WATCHDOG, MM_DEC, MM_LIM) + " " + Fmt(MAX_MM, MM_DEC, MM_LIM) + " "
                + Fmt(MAX_DEG, DEG_DEC, DEG_LIM);
        ELSEIF NOT said_hello THEN
            Err seqs, "HELLO", "say HELLO";
        ELSEIF verb = "PING" AND nfields = 2 THEN
            SendLine "PONG " + seqs;
        ELSEIF verb = "GET" AND nfields = 2 THEN
            SendState seqs;
        ELSEIF verb = "MOVE" THEN
            DoMove seqs;
        ELSEIF verb = "STOP" AND nfields = 2 THEN
            StopMove;
            ClearPath;
            StartMove;
            SendLine "STOPPED " + seqs;
        ELSEIF verb = "HOME" AND nfields = 2 THEN
            DoHome seqs;
        ELSEIF verb = "RESET" THEN
            Err seqs, "UNSUPPORTED", "RESET is virtual-only; place the parts, then HOME";
        ELSE
            Err seqs, "SYNTAX", "unknown verb or wrong number of fields";
        ENDIF
    ENDPROC

    ! Split body at single spaces into fields{1..nfields} (nfields = 9: too many).
    PROC Split(string body)
        VAR num pos := 1;
        VAR num sp;
        nfields := 0;
        WHILE pos <= StrLen(body) AND nfields < 8 DO
            sp := StrFind(body, pos, " ");
            nfields := nfields + 1;
            fields{nfields} := StrPart(body, pos, sp - pos);
            pos := sp + 1;
        ENDWHILE
        IF pos <= StrLen(body) nfields := 9;
    ENDPROC

    ! MOVE <seq> dx dy dz ax ay az: relative, in wHoles (the base frame), rotation about the
    ! TCP; answered after the motion (fine point) with the new state.
    PROC DoMove(string seqs)
        VAR num d{6};
        VAR robtarget target;
        VAR jointtarget joints;
        IF nfields <> 8 THEN
            Err seqs, "SYNTAX", "MOVE takes 6 numbers";
            RETURN;
        ENDIF
        FOR i FROM 1 TO 6 DO
            IF NOT StrToVal(fields{i + 2}, d{i}) THEN
                Err seqs, "SYNTAX", "MOVE: a number does not parse";
                RETURN;
            ENDIF
        ENDFOR
        FOR i FROM 1 TO 3 DO
            IF Abs(d{i}) > MAX_MM OR Abs(d{i + 3}) > MAX_DEG THEN
                Err seqs, "LIMIT", "beyond " + Fmt(MAX_MM, MM_DEC, MM_LIM) + " mm or "
                    + Fmt(MAX_DEG, DEG_DEC, DEG_LIM) + " deg per axis";
                RETURN;
            ENDIF
        ENDFOR
        target := CRobT(\Tool:=tMddpg \WObj:=wHoles);
        target.trans := target.trans + [d{1}, d{2}, d{3}];
        target.rot := OrientZYX(d{6}, d{5}, d{4}) * target.rot;
        joints := CalcJointT(target, tMddpg \WObj:=wHoles);   ! raises if out of reach
        MoveL target, vStep, fine, tMddpg \WObj:=wHoles;
        SendState seqs;
    ERROR
        IF ERRNO = ERR_ROBLIMIT OR ERRNO = ERR_OUTSIDE_REACH THEN
            Err seqs, "MOTION", "target out of reach: not moved";
            RETURN;
        ENDIF
        RAISE;
    ENDPROC

    ! HOME: straight up along Z of wHoles (out of the holes) to pHome's height, then to pHome.
    PROC DoHome(string seqs)
        VAR robtarget up;
        up := CRobT(\Tool:=tMddpg \WObj:=wHoles);
        IF up.trans.z < pHome.trans.z THEN
            up.trans.z := pHome.trans.z;
            MoveL up, vStep, fine, tMddpg \WObj:=wHoles;
        ENDIF
        MoveL pHome, vStep, fine, tMddpg \WObj:=wHoles;
        SendState seqs;
    ENDPROC

    ! POSE <seq> x y z ox oy oz (mm, deg: EulerZYX = fixed-axis X, Y, Z) and
    ! FORCE <seq> fx fy fz mx my mz (N, Nm) in wHoles.
    PROC SendState(string seqs)
        VAR robtarget p;
        VAR fcforcevector f;
        p := CRobT(\Tool:=tMddpg \WObj:=wHoles);
        f := FCGetForce(\WObj:=wHoles \ContactForce);
        SendLine "POSE " + seqs + " " + Fmt(p.trans.x, MM_DEC, MM_LIM) + " "
            + Fmt(p.trans.y, MM_DEC, MM_LIM) + " " + Fmt(p.trans.z, MM_DEC, MM_LIM) + " "
            + Fmt(EulerZYX(\X, p.rot), DEG_DEC, DEG_LIM) + " "
            + Fmt(EulerZYX(\Y, p.rot), DEG_DEC, DEG_LIM) + " "
            + Fmt(EulerZYX(\Z, p.rot), DEG_DEC, DEG_LIM);
        SendLine "FORCE " + seqs + " " + Fmt(FORCE_SIGN * f.xforce, MM_DEC, MM_LIM) + " "
            + Fmt(FORCE_SIGN * f.yforce, MM_DEC, MM_LIM) + " "
            + Fmt(FORCE_SIGN * f.zforce, MM_DEC, MM_LIM) + " "
            + Fmt(FORCE_SIGN * f.xtorque, DEG_DEC, DEG_LIM) + " "
            + Fmt(FORCE_SIGN * f.ytorque, DEG_DEC, DEG_LIM) + " "
            + Fmt(FORCE_SIGN * f.ztorque, DEG_DEC, DEG_LIM);
    ENDPROC

    PROC Err(string seqs, string code, string text)
        SendLine "ERR " + seqs + " " + code + " " + text;
    ENDPROC

    ! body (at most 76 characters) + "*HH" + LF: at most 80 bytes.
    PROC SendLine(string body)
        SocketSend client \Str:=body + "*" + Checksum(body) + LF;
    ENDPROC

    FUNC string Checksum(string body)
        VAR byte x := 0;
        VAR string h;
        FOR i FROM 1 TO StrLen(body) DO
            x := BitXOr(x, StrToByte(StrPart(body, i, 1) \Char));
        ENDFOR
        h := ByteToStr(x \Hex);
        IF StrLen(h) < 2 h := "0" + h;
        RETURN StrMap(h, "abcdef", "ABCDEF");
    ENDFUNC

    ! v with exactly dec decimals, saturated at +-lim (at most 9 characters).
    FUNC string Fmt(num v, num dec, num lim)
        VAR num a;
        VAR num scale := 1;
        VAR num n;
        VAR string whole;
        VAR string frac;
        FOR i FROM 1 TO dec DO
            scale := scale * 10;
        ENDFOR
        a := Abs(v);
        IF a > lim a := lim;
        n := Round(a * scale);                ! an integer below 2^24: exact in a num
        whole := NumToStr(n DIV scale, 0);
        frac := NumToStr(n MOD scale, 0);
        WHILE StrLen(frac) < dec DO
            frac := "0" + frac;
        ENDWHILE
        IF v < 0 AND n > 0 whole := "-" + whole;
        RETURN whole + "." + frac;
    ENDFUNC
ENDMODULE
